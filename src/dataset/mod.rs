//! Recorded datasets on disk, read into the types the cameras deliver, so the perception code
//! can run on real images without the robot.
//!
//! [`euroc`] reads the stereo cameras of the EuRoC MAV / ASL folder format, [`carmen`] the
//! 2-D laser logs of the CARMEN format.

pub mod carmen;
pub mod euroc;

pub use carmen::{CarmenError, CarmenLog, LaserScan, OdometrySource};
pub use euroc::{write_folder, write_sensor_yaml, EurocError, EurocPair, EurocStereo};
