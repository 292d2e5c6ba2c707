//! V4L2 camera drivers (the real laser-line and stereo cameras).
