//! The target template (vision.md §2.4): the largest square centred in the
//! upper-body box, side = min(w, h). It is what acquisition compares and the
//! tracker starts from (§4), so it should hold clothing, not background.

use super::geom::Region;

/// The largest square centred in `upper` (side min(w, h), same centre).
pub fn template_square(upper: &Region) -> Region {
    let side = upper.w.min(upper.h);
    Region::centred(upper.cx(), upper.cy(), side, side)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_is_centred_and_as_large_as_the_short_side() {
        let t = template_square(&Region::new(10.0, 20.0, 40.0, 100.0));
        assert_eq!(t, Region::new(10.0, 50.0, 40.0, 40.0));
        let t = template_square(&Region::new(0.0, 0.0, 90.0, 30.0));
        assert_eq!(t, Region::new(30.0, 0.0, 30.0, 30.0));
    }
}
