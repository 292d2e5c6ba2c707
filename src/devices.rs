//! Opening the robot's devices as the configuration says: the real drivers, or the simulator,
//! which replaces the devices and nothing else. Either way the wheel controller is driven by
//! the real serial driver (the simulated one listens on a pseudo-terminal).

use crate::config::{Backend, Config};
use dsloc_hal::serial::{SerialConfig, SerialWheelController};
use dsloc_hal::sim::controller::{SimControllerHandle, SimWheelController};
use dsloc_hal::sim::laser::{SimCameraFaults, SimLaserCamera};
use dsloc_hal::sim::stereo::SimStereoCamera;
use dsloc_hal::sim::truth::GroundTruth;
use dsloc_hal::sim::world::{World, WorldError};
use dsloc_hal::v4l2::{V4l2Camera, V4l2LaserCamera, V4l2StereoCamera};
use dsloc_hal::{CameraError, LaserLineCamera, LaserSwitch, SharedWheel, StereoCamera, WheelError};
use std::sync::Arc;

/// The wheel controller as the loop holds it (shared with the laser switch).
pub type Wheel = SharedWheel<SerialWheelController>;

/// The open devices.
#[derive(Debug)]
pub struct Devices {
    pub laser: Box<dyn LaserLineCamera>,
    pub stereo: Box<dyn StereoCamera>,
    pub wheel: Wheel,
    /// The simulator behind the devices, when `devices.backend = "sim"`.
    pub sim: Option<SimRobot>,
}

impl Devices {
    /// The wheel controller's port (for the simulator: its pseudo-terminal).
    pub fn wheel_name(&self) -> &str {
        dsloc_hal::WheelController::name(&self.wheel)
    }
}

/// What the simulator keeps besides the devices: its world, the ground truth, the firmware,
/// and the handles that inject faults. The handles are shared: clone them (or the `Arc`)
/// before the loop takes the devices, and inject faults while it runs.
#[derive(Debug)]
pub struct SimRobot {
    pub world: Arc<World>,
    pub truth: GroundTruth,
    /// The simulated wheel controller (unplug, replug, garbage, faults); when the last clone
    /// drops, the firmware thread ends.
    pub controller: Arc<SimControllerHandle>,
    /// Fault injection for the simulated laser camera's captures.
    pub laser_faults: SimCameraFaults,
    /// Fault injection for the simulated stereo pair's captures.
    pub stereo_faults: SimCameraFaults,
}

/// Why the devices could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The simulator's world file cannot be used.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A camera cannot be opened or configured.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The wheel controller cannot be opened, or the simulated one started.
    #[error(transparent)]
    Wheel(#[from] WheelError),
}

/// Open every device of `config` (which [`Config::load`] validated).
pub fn open(config: &Config) -> Result<Devices, OpenError> {
    match config.devices.backend {
        Backend::Linux => open_linux(config),
        Backend::Sim => open_sim(config, SimPort::Pty),
    }
}

/// As [`open`], except that the driver opens the simulated wheel controller by its stable
/// link ([`SimControllerHandle::link`], as it would open a `/dev/serial/by-id/...` name)
/// instead of its `/dev/pts/N`: then, after the controller is unplugged and
/// [`SimControllerHandle::replug`]ged, the driver's reconnect finds it again (tests of the
/// daemon's recovery). The real devices open as with [`open`].
pub fn open_with_stable_port(config: &Config) -> Result<Devices, OpenError> {
    match config.devices.backend {
        Backend::Linux => open_linux(config),
        Backend::Sim => open_sim(config, SimPort::Link),
    }
}

/// Which name of the simulated controller's port the driver opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SimPort {
    Pty,
    Link,
}

fn open_linux(config: &Config) -> Result<Devices, OpenError> {
    let d = &config.devices;
    let wheel = SharedWheel::new(SerialWheelController::open(&d.wheel)?);
    let switch: Option<Box<dyn LaserSwitch>> =
        d.laser_ambient.then(|| Box::new(wheel.clone()) as Box<dyn LaserSwitch>);
    let laser = V4l2LaserCamera::new(V4l2Camera::open(&d.laser_camera)?, switch);
    let stereo = V4l2StereoCamera::new(
        V4l2Camera::open(&d.stereo_left)?,
        V4l2Camera::open(&d.stereo_right)?,
    );
    Ok(Devices { laser: Box::new(laser), stereo: Box::new(stereo), wheel, sim: None })
}

fn open_sim(config: &Config, port: SimPort) -> Result<Devices, OpenError> {
    let s = &config.sim;
    let world = Arc::new(World::load(&config.world_path())?);
    let truth = GroundTruth::new(s.start_pose.to_pose());
    let base = s.base.on_floor(world.floor_slip);
    let controller = Arc::new(SimWheelController::spawn_in_world(
        world.clone(),
        base,
        truth.clone(),
        s.controller,
    )?);
    let port = match port {
        SimPort::Pty => controller.path(),
        SimPort::Link => controller.link(),
    };
    let serial = SerialConfig { port: port.to_string(), ..config.devices.wheel.clone() };
    let wheel = SharedWheel::new(SerialWheelController::open(&serial)?);
    // The devices render the rig as it truly is; the daemon keeps `config.calibration`.
    let cal = &config.calibration;
    // The sim cameras stream as configured: an MJPG camera's images are JPEG round trips.
    let d = &config.devices;
    let rig = s.true_rig(cal);
    let laser = SimLaserCamera::new(world.clone(), rig.laser, s.laser.clone(), truth.clone())?
        .with_pixel_format(d.laser_camera.pixel_format)
        .with_vibration(s.vibration.clone());
    let stereo = SimStereoCamera::new(world.clone(), cal.stereo, s.stereo.clone(), truth.clone())?
        .with_true_calibration(rig.stereo)?
        .with_pixel_formats(d.stereo_left.pixel_format, d.stereo_right.pixel_format)
        .with_vibration(s.vibration.clone());
    let (laser_faults, stereo_faults) = (laser.faults(), stereo.faults());
    Ok(Devices {
        laser: Box::new(laser),
        stereo: Box::new(stereo),
        wheel,
        sim: Some(SimRobot { world, truth, controller, laser_faults, stereo_faults }),
    })
}
