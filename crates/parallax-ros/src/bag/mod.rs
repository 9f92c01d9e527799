//! rosbag2 bags with MCAP storage: [`BagReader`] (a bag folder with `metadata.yaml`, or one
//! `.mcap` file: its topics, then its messages in file order, which is log-time order as
//! rosbag2 records) and [`BagWriter`] (a bag folder written under a temporary name and
//! renamed when complete, with each type's definition as its schema).

mod metadata;
mod reader;
mod writer;

pub use reader::{BagMessage, BagMessages, BagReader, TopicInfo};
pub use writer::{BagWriter, TopicId};
