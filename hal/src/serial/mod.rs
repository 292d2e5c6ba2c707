//! The wheel controller over a serial port: the line protocol and the driver.
