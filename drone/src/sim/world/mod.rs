//! The simulated world the camera sees (drone.md §3): scenarios, people, rendering, ground truth.
