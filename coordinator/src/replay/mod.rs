//! A recorded run played back (`coordinator replay RUN.mcap`): the MCAP
//! file read into a [`timeline::Timeline`] (every robot's pose at every
//! step, each formation with its time, faults and events, the scenario,
//! the report, the sketch), then drawn as one moment ([`moment`], the run
//! figure), as a video for slides ([`video`]) or served to the browser in
//! the sketch page's replay mode (`crate::web::replay`).

pub mod drawing;
pub mod moment;
pub mod timeline;
pub mod video;

pub use timeline::{ReplayError, Timeline};
