//! GHD — gradient-based, training-free human detection (vision.md §2).
