//! Depth calibration (drone.md §4.2): template detection, focal-length recovery, depth from size.
