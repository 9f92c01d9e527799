//! Messages survive CDR and a bag written by [`BagWriter`] reads back through
//! [`BagReader`] with its topics, types and order; a truncated bag is an error naming the
//! file after the messages before the cut; an unfinished writer leaves nothing.

use parallax_ros::bag::{BagReader, BagWriter};
use parallax_ros::cdr::{decode, encode, CDR_LE_HEADER};
use parallax_ros::msg::{
    CameraInfo, DisparityImage, Header, Image, OccupancyGrid, RosMessage, Time,
};

fn image(i: u32) -> Image {
    Image {
        header: Header {
            stamp: Time {
                sec: 100 + i as i32,
                nanosec: 5,
            },
            frame_id: "left".into(),
        },
        height: 2,
        width: 3,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: 3,
        data: vec![1, 2, 3, 4, 5, i as u8],
    }
}

#[test]
fn an_image_encodes_as_ros_2_cdr_and_decodes_back() {
    let m = image(7);
    let bytes = encode(&m).unwrap();
    assert_eq!(bytes[..4], CDR_LE_HEADER);
    // stamp (8), frame_id "left\0" (4 + 5), pad to 4, height, width
    assert_eq!(&bytes[4..8], &107i32.to_le_bytes());
    assert_eq!(&bytes[12..16], &5u32.to_le_bytes());
    assert_eq!(&bytes[16..21], b"left\0");
    assert_eq!(&bytes[24..28], &2u32.to_le_bytes());
    let back: Image = decode(&bytes, "test").unwrap();
    assert_eq!(back, m);
}

#[test]
fn a_short_or_garbled_message_is_an_error_naming_it() {
    let bytes = encode(&image(1)).unwrap();
    let e = decode::<Image>(&bytes[..20], "/stereo/left/image_raw #3").unwrap_err();
    assert!(e.to_string().contains("/stereo/left/image_raw #3"), "{e}");
    assert!(decode::<Image>(&[0, 1], "x").is_err());
    assert!(decode::<Image>(&[9, 9, 0, 0, 1, 2, 3, 4], "x").is_err());
}

#[test]
fn definitions_name_every_type_they_use() {
    let d = DisparityImage::definition();
    for section in [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: sensor_msgs/Image",
        "MSG: sensor_msgs/RegionOfInterest",
    ] {
        assert!(d.contains(section), "{section} missing from\n{d}");
    }
    assert!(OccupancyGrid::definition().contains("MSG: geometry_msgs/Quaternion"));
    assert!(CameraInfo::definition().starts_with("std_msgs/Header header\n"));
}

#[test]
fn a_written_bag_reads_back_in_order_and_a_truncated_one_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag");
    let mut w = BagWriter::create(&path).unwrap();
    let t = w.add_topic::<Image>("/cam/image").unwrap();
    for i in 0..20 {
        w.write(t, 1_000 + u64::from(i), &image(i)).unwrap();
    }
    assert_eq!(w.finish().unwrap(), path);
    assert!(path.join("metadata.yaml").is_file());
    let r = BagReader::open(&path).unwrap();
    assert_eq!(r.topics().len(), 1);
    assert_eq!(r.topics()[0].type_name, "sensor_msgs/msg/Image");
    assert_eq!(r.topics()[0].message_count, Some(20));
    let all: Vec<_> = r.messages().collect::<Result<_, _>>().unwrap();
    assert_eq!(all.len(), 20);
    for (i, m) in all.iter().enumerate() {
        assert_eq!(m.log_time_ns, 1_000 + i as u64);
        let img: Image = decode(&m.data, "m").unwrap();
        assert_eq!(img.data[5], i as u8);
    }
    // the lone .mcap reads too (topics from its summary)
    let mcap = path.join("bag_0.mcap");
    let lone = BagReader::open(&mcap).unwrap();
    assert_eq!(lone.topics()[0].message_count, Some(20));
    // cut the file in half: the messages before the cut, then an error naming the file
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let opened = BagReader::open(&cut);
    let err = match opened {
        Err(e) => e.to_string(),
        Ok(r) => {
            let mut n = 0;
            let mut err = None;
            for m in r.messages() {
                match m {
                    Ok(_) => n += 1,
                    Err(e) => err = Some(e.to_string()),
                }
            }
            assert!(n <= 20);
            err.expect("a truncated bag ends in an error")
        }
    };
    assert!(err.contains("cut.mcap"), "{err}");
}

#[test]
fn an_unfinished_bag_leaves_nothing_under_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag");
    {
        let mut w = BagWriter::create(&path).unwrap();
        let t = w.add_topic::<Image>("/cam/image").unwrap();
        w.write(t, 1, &image(0)).unwrap();
        // dropped without finish
    }
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A record whose length field claims more than any bag holds is an error, not an
/// allocation abort (found by `parallax-cli/tests/fuzz_parsers.rs`: the mcap crate
/// allocates a record's stated length before reading it unless told a limit).
#[test]
fn a_record_length_past_the_file_is_an_error_not_an_abort() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag");
    let mut w = BagWriter::create(&path).unwrap();
    let t = w.add_topic::<Image>("/cam/image").unwrap();
    for i in 0..3 {
        w.write(t, u64::from(i), &image(i)).unwrap();
    }
    w.finish().unwrap();
    let mut bytes = std::fs::read(path.join("bag_0.mcap")).unwrap();
    // after the 8-byte magic: the Header record's opcode, then its u64 length
    bytes[9..17].copy_from_slice(&0x0a00_0000_0000_0000u64.to_le_bytes());
    let bad = dir.path().join("huge_record.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let err = match BagReader::open(&bad) {
        Err(e) => e.to_string(),
        Ok(r) => r
            .messages()
            .find_map(|m| m.err())
            .expect("a record longer than the file ends in an error")
            .to_string(),
    };
    assert!(err.contains("huge_record.mcap"), "{err}");
}
