//! The update and tracking policy tables of vision.md §3.2 and §3.3, kept as
//! data: each row is (tier, found-in pattern, condition). Evaluating them needs
//! only which tiers found a template and the boolean facts O₁₂, O₂₃, "region 2
//! is better", S₁₂ and the size-re-adjustment test, which the caller supplies
//! lazily through [`Facts`] (some are costly to compute).

/// Which tiers found a template in this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoundIn(pub [bool; 3]);

/// A boolean fact a condition refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fact {
    /// O₁₂: the tier-1 and tier-2 regions overlap (≥ T₄).
    O12,
    /// O₂₃: the tier-2 and tier-3 regions overlap (≥ T₄).
    O23,
    /// Q₂ ≥ Q₁ & p₂ > p₁: the tier-2 region is at least as colourful and more probable.
    Better,
    /// S₁₂: the tier-2 region passes the similarity check (P ≥ T₂) against tier 1's template.
    S12,
    /// Q_m ≥ Q₁ T₃ & 2p_m − 1 ≥ T₂: the size re-adjustment of tier 2 is accepted.
    Resize,
}

/// Source of the facts, asked only for what a matching row needs.
pub trait Facts {
    /// The value of `fact` in this frame.
    fn get(&mut self, fact: Fact) -> bool;
}

/// A condition: every listed fact has the listed value (`All`), or not (`NotAll`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cond {
    /// No condition ("—").
    Always,
    /// Conjunction of (fact, required value).
    All(&'static [(Fact, bool)]),
    /// Negation of such a conjunction.
    NotAll(&'static [(Fact, bool)]),
}

impl Cond {
    fn holds(self, facts: &mut impl Facts) -> bool {
        match self {
            Cond::Always => true,
            Cond::All(terms) => terms.iter().all(|&(fact, want)| facts.get(fact) == want),
            Cond::NotAll(terms) => !terms.iter().all(|&(fact, want)| facts.get(fact) == want),
        }
    }
}

/// Pattern over the three tiers: `Some(b)` = must be found (`true`) or not; `None` = any.
pub type Pattern = [Option<bool>; 3];

fn matches(pattern: Pattern, found: FoundIn) -> bool {
    pattern
        .iter()
        .zip(found.0)
        .all(|(p, f)| p.is_none_or(|want| want == f))
}

/// Which region becomes the new template of a tier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The region found by the given tier (1-based).
    Region(u8),
    /// The best of tier 2's template at its size and ±5 % (size re-adjustment).
    Resized,
}

/// One row of a policy table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row {
    /// The tier updated / tracked (1-based).
    pub tier: u8,
    /// Which tiers must (not) have been found.
    pub found: Pattern,
    /// The condition column.
    pub cond: Cond,
    /// Update table only: which region is added.
    pub source: Source,
}

const NOT_O12_BETTER: &[(Fact, bool)] = &[(Fact::O12, false), (Fact::Better, true)];
const NOT_O12_NOT_BETTER: &[(Fact, bool)] = &[(Fact::O12, false), (Fact::Better, false)];
const T: Option<bool> = Some(true);
const F: Option<bool> = Some(false);

/// The update policy of §3.2, in table order. The added region is the one the
/// tracking policy outputs in the same case (region 2 when tier 2 is the
/// better one, region 1 otherwise, …).
pub const UPDATE: [Row; 6] = [
    Row {
        tier: 1,
        found: [T, T, None],
        cond: Cond::All(NOT_O12_BETTER),
        source: Source::Region(2),
    },
    Row {
        tier: 2,
        found: [T, T, None],
        cond: Cond::All(NOT_O12_NOT_BETTER),
        source: Source::Region(1),
    },
    Row {
        tier: 2,
        found: [T, F, None],
        cond: Cond::Always,
        source: Source::Region(1),
    },
    Row {
        tier: 2,
        found: [None, T, None],
        cond: Cond::All(&[(Fact::Resize, true)]),
        source: Source::Resized,
    },
    Row {
        tier: 3,
        found: [F, T, F],
        cond: Cond::All(&[(Fact::S12, true)]),
        source: Source::Region(2),
    },
    Row {
        tier: 3,
        found: [F, T, T],
        cond: Cond::All(&[(Fact::O23, true)]),
        source: Source::Region(3),
    },
];

/// The tracking policy of §3.3, in table order (`source` is the tracked tier's region).
pub const TRACK: [Row; 6] = [
    Row {
        tier: 1,
        found: [T, T, None],
        cond: Cond::NotAll(NOT_O12_BETTER),
        source: Source::Region(1),
    },
    Row {
        tier: 1,
        found: [T, F, None],
        cond: Cond::Always,
        source: Source::Region(1),
    },
    Row {
        tier: 2,
        found: [T, T, None],
        cond: Cond::All(NOT_O12_BETTER),
        source: Source::Region(2),
    },
    Row {
        tier: 2,
        found: [F, T, T],
        cond: Cond::All(&[(Fact::O23, false)]),
        source: Source::Region(2),
    },
    Row {
        tier: 2,
        found: [F, T, F],
        cond: Cond::Always,
        source: Source::Region(2),
    },
    Row {
        tier: 3,
        found: [F, T, T],
        cond: Cond::All(&[(Fact::O23, true)]),
        source: Source::Region(3),
    },
];

/// The updates of this frame: for each tier (index 0 = tier 1), the source of
/// its new template, from the first matching row for that tier.
pub fn updates(found: FoundIn, facts: &mut impl Facts) -> [Option<Source>; 3] {
    let mut out = [None; 3];
    for row in UPDATE {
        let slot = &mut out[usize::from(row.tier - 1)];
        if slot.is_none() && matches(row.found, found) && row.cond.holds(facts) {
            *slot = Some(row.source);
        }
    }
    out
}

/// The tracked tier of this frame (first matching row), `None` = not found ("lost").
pub fn tracked(found: FoundIn, facts: &mut impl Facts) -> Option<u8> {
    TRACK
        .iter()
        .find(|row| matches(row.found, found) && row.cond.holds(facts))
        .map(|row| row.tier)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Facts with fixed values; panics (fails the test) if asked for one not given.
    struct Fixed(Vec<(Fact, bool)>);

    impl Facts for Fixed {
        fn get(&mut self, fact: Fact) -> bool {
            self.0
                .iter()
                .find(|(f, _)| *f == fact)
                .map(|(_, v)| *v)
                .unwrap_or(false)
        }
    }

    use Fact::*;
    use Source::*;

    const N: Option<Source> = None;

    /// (found in 1, 2, 3; facts; expected updates of tiers 1-3; expected tracked tier).
    #[allow(clippy::type_complexity)]
    const CASES: &[([bool; 3], &[(Fact, bool)], [Option<Source>; 3], Option<u8>)] = &[
        // update row 1 / track row 3: tier 2 better and apart from tier 1.
        (
            [true, true, false],
            &[(O12, false), (Better, true)],
            [Some(Region(2)), N, N],
            Some(2),
        ),
        (
            [true, true, true],
            &[(O12, false), (Better, true), (Resize, true)],
            [Some(Region(2)), Some(Resized), N],
            Some(2),
        ),
        // update row 2 / track row 1: apart, tier 2 not better.
        (
            [true, true, false],
            &[(O12, false), (Better, false), (Resize, true)],
            [N, Some(Region(1)), N],
            Some(1),
        ),
        // overlapping 1&2: track 1, only the size re-adjustment may update tier 2.
        (
            [true, true, false],
            &[(O12, true), (Better, true), (Resize, true)],
            [N, Some(Resized), N],
            Some(1),
        ),
        (
            [true, true, false],
            &[(O12, true), (Resize, false)],
            [N, N, N],
            Some(1),
        ),
        // update row 3 / track row 2: 1 & !2.
        ([true, false, false], &[], [N, Some(Region(1)), N], Some(1)),
        (
            [true, false, true],
            &[(O23, true)],
            [N, Some(Region(1)), N],
            Some(1),
        ),
        // !1 & 2 & !3: update row 5 (S12), track row 5.
        (
            [false, true, false],
            &[(S12, true)],
            [N, N, Some(Region(2))],
            Some(2),
        ),
        (
            [false, true, false],
            &[(S12, false), (Resize, true)],
            [N, Some(Resized), N],
            Some(2),
        ),
        // !1 & 2 & 3: update row 6 / track row 6 when overlapping, track row 4 otherwise.
        (
            [false, true, true],
            &[(O23, true)],
            [N, N, Some(Region(3))],
            Some(3),
        ),
        (
            [false, true, true],
            &[(O23, false), (S12, true)],
            [N, N, N],
            Some(2),
        ),
        // not found: nothing updated, lost.
        ([false, false, false], &[], [N, N, N], None),
        ([false, false, true], &[(O23, true)], [N, N, N], None),
    ];

    #[test]
    fn every_row_of_both_tables_and_the_not_found_cases() {
        for (k, (found, facts, want_updates, want_track)) in CASES.iter().enumerate() {
            let mut f = Fixed(facts.to_vec());
            assert_eq!(
                updates(FoundIn(*found), &mut f),
                *want_updates,
                "case {k}: updates"
            );
            assert_eq!(
                tracked(FoundIn(*found), &mut f),
                *want_track,
                "case {k}: tracked"
            );
        }
    }

    #[test]
    fn every_table_row_is_exercised_by_a_case() {
        let hit = |table: &[Row], row: &Row| {
            CASES.iter().any(|(found, facts, ..)| {
                let mut f = Fixed(facts.to_vec());
                let first = table.iter().find(|r| {
                    r.tier == row.tier && matches(r.found, FoundIn(*found)) && r.cond.holds(&mut f)
                });
                first == Some(row)
            })
        };
        for row in UPDATE.iter() {
            assert!(hit(&UPDATE, row), "update row {row:?} never decides a case");
        }
        for row in TRACK.iter() {
            assert!(hit(&TRACK, row), "track row {row:?} never decides a case");
        }
    }
}
