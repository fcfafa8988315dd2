//! The `Tracker` trait shared by TTT and the OpenCV trackers (vision.md §3).
