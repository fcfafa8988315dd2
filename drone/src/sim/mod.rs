//! The built-in AR.Drone 2.0 simulator (drone.md §3): a separate protocol peer
//! on loopback with flight dynamics, a simulated clock and a rendered world.

pub mod world;
