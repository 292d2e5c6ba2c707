//! `dsloc/frame/laser` and `dsloc/frame/stereo`: the capture threads publish every frame here
//! (zero-copy: the pixels are written once, into shared memory); the localizer and any other
//! process subscribe.
//!
//! Payload: `images` row-major 8-bit gray images of `width` × `height`, one after the other —
//! laser: laser-on then (when present) laser-off; stereo: left then right.

use super::{Ipc, IpcError, TransferError, IPC_VERSION};
use dsloc_hal::{FrameMeta, GrayImage, LaserFrame, Stamp, StereoFrame};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

pub const LASER_FRAME_SERVICE: &str = "dsloc/frame/laser";
pub const STEREO_FRAME_SERVICE: &str = "dsloc/frame/stereo";

/// Frames are large: few readers, short queues (the shared memory holds every queued frame).
const MAX_SUBSCRIBERS: usize = 4;
const BUFFER: usize = 2;

/// What precedes a frame's pixels. `#[repr(C)]`; 40 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("dsloc_FrameHeader_v1")]
pub struct FrameHeader {
    /// [`IPC_VERSION`] of the sender.
    pub version: u32,
    /// Images in the payload (laser: 1 or 2, stereo: 2).
    pub images: u32,
    /// The camera's frame sequence number.
    pub seq: u64,
    /// Exposure of the first image, on the device's clock, ns.
    pub stamp_ns: u64,
    /// Exposure of the second image (stereo: right; laser: = `stamp_ns`).
    pub second_stamp_ns: u64,
    pub width: u32,
    pub height: u32,
}

type Factory = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    ipc::Service,
    [u8],
    FrameHeader,
>;

fn service(ipc: &Ipc, name: &'static str) -> Result<Factory, IpcError> {
    let err = |reason: String| IpcError::Service { service: name.into(), reason };
    let service_name: ServiceName = name.try_into().map_err(|e| err(format!("{e:?}")))?;
    ipc.node()
        .service_builder(&service_name)
        .publish_subscribe::<[u8]>()
        .user_header::<FrameHeader>()
        .max_publishers(1)
        .max_subscribers(MAX_SUBSCRIBERS)
        .subscriber_max_buffer_size(BUFFER)
        .subscriber_max_borrowed_samples(1)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| err(e.to_string()))
}

/// Publishes one camera's frames.
pub struct FramePublisher {
    name: &'static str,
    publisher: Publisher<ipc::Service, [u8], FrameHeader>,
}

impl std::fmt::Debug for FramePublisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FramePublisher({})", self.name)
    }
}

impl FramePublisher {
    /// A publisher on `service` ([`LASER_FRAME_SERVICE`] or [`STEREO_FRAME_SERVICE`]) for
    /// frames of two images of `width` × `height` at most.
    pub fn create(
        ipc: &Ipc,
        service_name: &'static str,
        width: u32,
        height: u32,
    ) -> Result<Self, IpcError> {
        let max = 2 * width as usize * height as usize;
        let publisher = service(ipc, service_name)?
            .publisher_builder()
            .initial_max_slice_len(max)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| IpcError::Port { service: service_name.into(), reason: e.to_string() })?;
        Ok(FramePublisher { name: service_name, publisher })
    }

    fn send(&self, header: FrameHeader, images: &[&GrayImage]) -> Result<(), TransferError> {
        let service = || self.name.to_string();
        let len: usize = images.iter().map(|i| i.as_slice().len()).sum();
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| TransferError::Loan { service: service(), reason: e.to_string() })?;
        *sample.user_header_mut() = header;
        let mut bytes = images.iter().flat_map(|i| i.as_slice().iter().copied());
        let sample = sample.write_from_fn(|_| bytes.next().unwrap_or(0));
        sample
            .send()
            .map_err(|e| TransferError::Send { service: service(), reason: e.to_string() })?;
        Ok(())
    }

    /// Publish a laser frame.
    pub fn publish_laser(&self, frame: &LaserFrame) -> Result<(), TransferError> {
        let mut images = vec![&frame.laser_on];
        images.extend(frame.laser_off.as_ref());
        self.send(header(&frame.meta, frame.meta.stamp, &frame.laser_on, images.len()), &images)
    }

    /// Publish a stereo pair.
    pub fn publish_stereo(&self, frame: &StereoFrame) -> Result<(), TransferError> {
        let h = header(&frame.meta, frame.right_stamp, &frame.left, 2);
        self.send(h, &[&frame.left, &frame.right])
    }
}

fn header(meta: &FrameMeta, second: Stamp, first: &GrayImage, images: usize) -> FrameHeader {
    FrameHeader {
        version: IPC_VERSION,
        images: images as u32,
        seq: meta.seq,
        stamp_ns: meta.stamp.0,
        second_stamp_ns: second.0,
        width: first.width(),
        height: first.height(),
    }
}

/// Receives one camera's frames.
pub struct FrameSubscriber {
    name: &'static str,
    subscriber: Subscriber<ipc::Service, [u8], FrameHeader>,
}

impl std::fmt::Debug for FrameSubscriber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FrameSubscriber({})", self.name)
    }
}

impl FrameSubscriber {
    pub fn create(ipc: &Ipc, service_name: &'static str) -> Result<Self, IpcError> {
        let subscriber =
            service(ipc, service_name)?.subscriber_builder().buffer_size(BUFFER).create().map_err(
                |e| IpcError::Port { service: service_name.into(), reason: e.to_string() },
            )?;
        Ok(FrameSubscriber { name: service_name, subscriber })
    }

    /// The next frame's header and images, if one has arrived (the pixels are copied out of
    /// shared memory, so the sample is released at once).
    pub fn try_receive(&self) -> Result<Option<(FrameHeader, Vec<GrayImage>)>, TransferError> {
        let bad = |reason: String| TransferError::BadSample { service: self.name.into(), reason };
        let Some(sample) = self.subscriber.receive().map_err(|e| TransferError::Receive {
            service: self.name.into(),
            reason: e.to_string(),
        })?
        else {
            return Ok(None);
        };
        let h = *sample.user_header();
        if h.version != IPC_VERSION {
            return Err(bad(format!("version {} (expected {IPC_VERSION})", h.version)));
        }
        let size = h.width as usize * h.height as usize;
        let payload = sample.payload();
        if size == 0 || payload.len() != size * h.images as usize {
            return Err(bad(format!(
                "{} bytes for {} images of {}x{}",
                payload.len(),
                h.images,
                h.width,
                h.height
            )));
        }
        let images = payload
            .chunks_exact(size)
            .map(|c| {
                GrayImage::from_vec(h.width, h.height, c.to_vec()).map_err(|e| bad(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Some((h, images)))
    }

    /// The next laser frame, if one has arrived.
    pub fn try_receive_laser(&self) -> Result<Option<LaserFrame>, TransferError> {
        Ok(self.try_receive()?.map(|(h, mut images)| {
            let laser_off = (images.len() > 1).then(|| images.pop()).flatten();
            let laser_on = images.swap_remove(0);
            LaserFrame {
                meta: FrameMeta { seq: h.seq, stamp: Stamp(h.stamp_ns) },
                laser_on,
                laser_off,
            }
        }))
    }

    /// The next stereo pair, if one has arrived.
    pub fn try_receive_stereo(&self) -> Result<Option<StereoFrame>, TransferError> {
        let Some((h, mut images)) = self.try_receive()? else { return Ok(None) };
        let (Some(right), Some(left)) = (images.pop(), images.pop()) else {
            return Err(TransferError::BadSample {
                service: self.name.into(),
                reason: format!("{} images in a stereo frame", h.images),
            });
        };
        Ok(Some(StereoFrame {
            meta: FrameMeta { seq: h.seq, stamp: Stamp(h.stamp_ns) },
            right_stamp: Stamp(h.second_stamp_ns),
            left,
            right,
        }))
    }
}
