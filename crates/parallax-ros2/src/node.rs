//! The node itself: one DDS participant on the domain, one ROS 2 node, the subscriptions
//! of the source and the publishers of the sink.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use parallax_pipeline::{GRID_TOPIC, MAP_TOPIC};
use parallax_ros::convert::DisparityRange;
use parallax_ros::msg::{
    CameraInfo, CompressedImage, DisparityImage, Image, OccupancyGrid, Odometry, PointCloud2,
    RosMessage,
};
use ros2_client::{Context, ContextOptions, MessageTypeName, Node, NodeName, NodeOptions};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::Ros2Error;
use crate::names::topic_name;
use crate::qos::QosChoice;
use crate::sink::{Ros2Sink, Ros2StereoSink};
use crate::source::{ImageSubscription, Ros2Source, Ros2SourceOptions, Subscriptions, Warn};

/// How the node joins the ROS 2 graph.
#[derive(Clone, Debug)]
pub struct Ros2NodeOptions {
    /// The DDS domain (`ROS_DOMAIN_ID`), 0-232.
    pub domain_id: u16,
    /// The node's name (`parallax`) and namespace (`/`).
    pub node_name: String,
    pub node_namespace: String,
    pub qos: QosChoice,
    pub source: Ros2SourceOptions,
    /// The namespace of `NS/disparity` and `NS/points2`.
    pub output_namespace: String,
    /// The matcher's search (the disparity messages' min / max).
    pub range: DisparityRange,
}

/// The node; keep it alive while its source and sink are in use.
pub struct Ros2Node {
    _context: Context,
    _node: Node,
    /// The topics it publishes.
    pub published: Vec<String>,
}

/// `pkg/msg/Type` as a DDS type name (`pkg::msg::dds_::Type_` on the wire).
fn type_name<M: RosMessage>() -> MessageTypeName {
    let pkg = M::TYPE_NAME.split('/').next().unwrap_or_default();
    let name = M::TYPE_NAME.rsplit('/').next().unwrap_or_default();
    MessageTypeName::new(pkg, name)
}

fn create(what: &str) -> impl Fn(ros2_client::ros2::CreateError) -> Ros2Error + '_ {
    move |e| Ros2Error::Create {
        what: what.to_string(),
        problem: e.to_string(),
    }
}

fn subscription<M: RosMessage + DeserializeOwned + 'static>(
    node: &mut Node,
    topic: &str,
    qos: QosChoice,
) -> Result<ros2_client::Subscription<M>, Ros2Error> {
    let what = format!("subscribing {topic} ({})", M::TYPE_NAME);
    let t = node
        .create_topic(&topic_name(topic)?, type_name::<M>(), &qos.subscription())
        .map_err(create(&what))?;
    node.create_subscription::<M>(&t, Some(qos.subscription()))
        .map_err(create(&what))
}

fn publisher<M: RosMessage + Serialize>(
    node: &mut Node,
    topic: &str,
    qos: QosChoice,
) -> Result<(String, ros2_client::Publisher<M>), Ros2Error> {
    let what = format!("publishing {topic} ({})", M::TYPE_NAME);
    let t = node
        .create_topic(&topic_name(topic)?, type_name::<M>(), &qos.publisher())
        .map_err(create(&what))?;
    let p = node
        .create_publisher::<M>(&t, Some(qos.publisher()))
        .map_err(create(&what))?;
    Ok((topic.to_string(), p))
}

impl Ros2Node {
    /// Joins the domain and makes the subscriptions and publishers: the source, the
    /// stereo sink (disparity and cloud, published from the stereo thread) and the map
    /// sink. `stop` ends the source's stream (Ctrl-C), `warn` takes the warnings (once per
    /// cause).
    pub fn open(
        options: &Ros2NodeOptions,
        stop: Arc<AtomicBool>,
        warn: Warn,
    ) -> Result<(Self, Ros2Source, Ros2StereoSink, Ros2Sink), Ros2Error> {
        let context = Context::with_options(ContextOptions::new().domain_id(options.domain_id))
            .map_err(create(&format!(
                "joining DDS domain {} (ROS_DOMAIN_ID)",
                options.domain_id
            )))?;
        let node_name =
            NodeName::new(&options.node_namespace, &options.node_name).map_err(|e| {
                Ros2Error::Name {
                    name: format!("{}/{}", options.node_namespace, options.node_name),
                    problem: format!("{e:?}"),
                }
            })?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| Ros2Error::Create {
                what: "creating the ROS 2 node".into(),
                problem: e.to_string(),
            })?;
        let (q, t) = (options.qos, &options.source.topics);
        let images = if options.source.compressed {
            [
                ImageSubscription::Compressed(subscription::<CompressedImage>(
                    &mut node, &t.left, q,
                )?),
                ImageSubscription::Compressed(subscription::<CompressedImage>(
                    &mut node, &t.right, q,
                )?),
            ]
        } else {
            [
                ImageSubscription::Raw(subscription::<Image>(&mut node, &t.left, q)?),
                ImageSubscription::Raw(subscription::<Image>(&mut node, &t.right, q)?),
            ]
        };
        let infos = [
            subscription::<CameraInfo>(&mut node, &t.left_info, q)?,
            subscription::<CameraInfo>(&mut node, &t.right_info, q)?,
        ];
        let odom = match &options.source.odom_topic {
            Some(topic) => Some(subscription::<Odometry>(&mut node, topic, q)?),
            None => None,
        };
        let ns = options.output_namespace.trim_end_matches('/');
        let disparity = publisher::<DisparityImage>(&mut node, &format!("{ns}/disparity"), q)?;
        let points = publisher::<PointCloud2>(&mut node, &format!("{ns}/points2"), q)?;
        let grid = publisher::<OccupancyGrid>(&mut node, GRID_TOPIC, q)?;
        let map = match &options.source.odom_topic {
            Some(_) => Some(publisher::<OccupancyGrid>(&mut node, MAP_TOPIC, q)?),
            None => None,
        };
        let mut published = vec![disparity.0.clone(), points.0.clone(), grid.0.clone()];
        if let Some((m, _)) = &map {
            published.push(m.clone());
        }
        let description = format!(
            "ROS 2 domain {} ({} and {})",
            options.domain_id, t.left, t.right
        );
        let source = Ros2Source::new(
            Subscriptions {
                images,
                infos,
                odom,
            },
            options.source.clone(),
            stop,
            warn.clone(),
            description,
        )?;
        let stereo_sink = Ros2StereoSink::new(disparity, points, options.range, warn.clone());
        let sink = Ros2Sink::new(grid, map, warn);
        Ok((
            Self {
                _context: context,
                _node: node,
                published,
            },
            source,
            stereo_sink,
            sink,
        ))
    }
}
