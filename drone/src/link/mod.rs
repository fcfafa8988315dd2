//! The GCS side of the AR.Drone 2.0 link (drone.md §2).
