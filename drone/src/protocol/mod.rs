//! AR.Drone 2.0 wire protocol codec (drone.md §1): AT commands, navdata, PaVE.
