//! What devices this machine has: V4L2 capture devices with their formats, serial ports.
