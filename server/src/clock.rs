//! Wall-clock time, for the stamps the station writes into files, ids and status.

use std::time::Duration;

/// Time since the Unix epoch, now. A clock set before 1970 reads as the epoch itself: a stamp
/// is a label, and a wrong label is better than failing the write or status it labels.
pub fn unix_now() -> Duration {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default()
}
