//! Scripted mocks of each device, for unit tests of error paths.
