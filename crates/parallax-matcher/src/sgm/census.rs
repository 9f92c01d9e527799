//! Census transform: each pixel becomes the bit string "neighbour darker than me" over a
//! `width x height` window (borders replicate the edge pixel). Robust to gain and offset
//! between the cameras and to grey-level noise below the local contrast, which is why SGM
//! matches on it (chosen on the ground truth, see `docs/sgm.md`).

use parallax_image::GrayImage;

/// Census bits of image rows `rows` into `out` (`rows.len() * width` u64, row-major).
/// `pad` and `plane` are scratch (window rows padded by `rx`; one byte per pixel).
#[inline(always)]
pub(crate) fn census_rows(
    img: &GrayImage,
    rows: std::ops::Range<usize>,
    (rx, ry): (usize, usize),
    out: &mut [u64],
    pad: &mut Vec<u8>,
    plane: &mut Vec<u8>,
) {
    let (w, h) = (img.width(), img.height());
    let pw = w + 2 * rx;
    let wh = 2 * ry + 1;
    pad.resize(pw * wh, 0);
    for (k, y) in rows.enumerate() {
        // the window's rows, each padded left and right by replication
        for (i, dy) in (0..wh).enumerate() {
            let yy = (y + dy).saturating_sub(ry).min(h - 1);
            let src = img.row(yy);
            let dst = &mut pad[i * pw..(i + 1) * pw];
            dst[..rx].fill(src[0]);
            dst[rx..rx + w].copy_from_slice(src);
            dst[rx + w..].fill(src[w - 1]);
        }
        let bits = &mut out[k * w..(k + 1) * w];
        bits.fill(0);
        let centre = &pad[ry * pw + rx..][..w];
        // neighbour k (row-major, centre skipped) sets bit k. Eight neighbours at a time
        // build one byte plane in u8 lanes (wide vectors), then the plane is shifted in.
        let neighbours = (0..wh)
            .flat_map(|i| (0..2 * rx + 1).map(move |dx| (i, dx)))
            .filter(|&(i, dx)| !(i == ry && dx == rx));
        let mut group = [(0usize, 0usize); 8];
        let mut n_in_group = 0;
        let mut shift = 0;
        let total = wh * (2 * rx + 1) - 1;
        for (idx, nb) in neighbours.enumerate() {
            group[n_in_group] = nb;
            n_in_group += 1;
            if n_in_group == 8 || idx + 1 == total {
                plane.clear();
                plane.resize(w, 0);
                for (bit, &(i, dx)) in group[..n_in_group].iter().enumerate() {
                    let nrow = &pad[i * pw + dx..][..w];
                    for ((p, &n), &c) in plane.iter_mut().zip(nrow).zip(centre) {
                        *p |= u8::from(n < c) << bit;
                    }
                }
                for (b, &p) in bits.iter_mut().zip(plane.iter()) {
                    *b |= u64::from(p) << shift;
                }
                shift += 8;
                n_in_group = 0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parallax_image::Image;

    #[test]
    fn census_of_a_ramp_marks_the_darker_side() {
        let img: GrayImage = Image::from_fn(8, 5, |x, _| (x * 10) as u8);
        let mut out = vec![0; 8 * 5];
        census_rows(
            &img,
            0..5,
            (1, 1),
            &mut out,
            &mut Vec::new(),
            &mut Vec::new(),
        );
        // 3x3 window, neighbour k (row-major, centre skipped) is bit k: the left column
        // (neighbours 0, 3, 5) is darker
        let v = out[2 * 8 + 4];
        assert_eq!(v, 0b0010_1001);
        // left border replicates: the left neighbours equal the centre, not darker
        assert_eq!(out[2 * 8], 0);
    }
}
