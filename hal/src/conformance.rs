//! Conformance checks written once and run against every backend of a device trait.
