//! The problem files shipped in `problems/`, compiled in, so that commands that use them
//! by default (`linkopt bench`) work from any directory.

/// (name, TOML text) of every shipped problem file, sorted by name.
pub const PROBLEMS: &[(&str, &str)] = &[
    (
        "thesis-3.6-uniform",
        include_str!("../problems/thesis-3.6-uniform.toml"),
    ),
    (
        "thesis-3.7.5-max-bandwidth",
        include_str!("../problems/thesis-3.7.5-max-bandwidth.toml"),
    ),
    (
        "thesis-3.7.5-max-f1",
        include_str!("../problems/thesis-3.7.5-max-f1.toml"),
    ),
    (
        "thesis-3.7.5-max-f2",
        include_str!("../problems/thesis-3.7.5-max-f2.toml"),
    ),
    (
        "thesis-3.7.5-max-f3",
        include_str!("../problems/thesis-3.7.5-max-f3.toml"),
    ),
    (
        "thesis-prob1-min-tip-deflection",
        include_str!("../problems/thesis-prob1-min-tip-deflection.toml"),
    ),
    (
        "thesis-prob1-min-tip-deflection-1.3M",
        include_str!("../problems/thesis-prob1-min-tip-deflection-1.3M.toml"),
    ),
    (
        "thesis-prob2-max-beam-f1",
        include_str!("../problems/thesis-prob2-max-beam-f1.toml"),
    ),
    (
        "thesis-prob2-max-beam-f1-1.3M",
        include_str!("../problems/thesis-prob2-max-beam-f1-1.3M.toml"),
    ),
    (
        "thesis-prob2-max-beam-f1-mu0.2",
        include_str!("../problems/thesis-prob2-max-beam-f1-mu0.2.toml"),
    ),
    (
        "thesis-prob3-max-system-f1",
        include_str!("../problems/thesis-prob3-max-system-f1.toml"),
    ),
    (
        "thesis-prob3-max-system-f1-1.3M",
        include_str!("../problems/thesis-prob3-max-system-f1-1.3M.toml"),
    ),
];

/// (name, TOML text) of the other shipped single-link optimisation problems the quality
/// suite runs (buckling, stress, supports, sections, payload ranges), sorted by name.
pub const SUITE_PROBLEMS: &[(&str, &str)] = &[
    (
        "clamped-clamped-max-f1",
        include_str!("../problems/clamped-clamped-max-f1.toml"),
    ),
    (
        "clamped-pinned-max-f1",
        include_str!("../problems/clamped-pinned-max-f1.toml"),
    ),
    (
        "min-mass-buckling-limit",
        include_str!("../problems/min-mass-buckling-limit.toml"),
    ),
    (
        "min-mass-f1-40hz",
        include_str!("../problems/min-mass-f1-40hz.toml"),
    ),
    (
        "min-mass-stress-limit",
        include_str!("../problems/min-mass-stress-limit.toml"),
    ),
    (
        "min-mass-stress-limit-self-weight",
        include_str!("../problems/min-mass-stress-limit-self-weight.toml"),
    ),
    (
        "min-tip-deflection-system-f1-60hz",
        include_str!("../problems/min-tip-deflection-system-f1-60hz.toml"),
    ),
    (
        "openmdao-beam-50",
        include_str!("../problems/openmdao-beam-50.toml"),
    ),
    (
        "payload-range-bandwidth",
        include_str!("../problems/payload-range-bandwidth.toml"),
    ),
    (
        "payload-range-max-min-f1",
        include_str!("../problems/payload-range-max-min-f1.toml"),
    ),
    (
        "payload-range-max-min-f1-ratio",
        include_str!("../problems/payload-range-max-min-f1-ratio.toml"),
    ),
    (
        "pinned-pinned-max-f1",
        include_str!("../problems/pinned-pinned-max-f1.toml"),
    ),
    (
        "sprung-link-min-tip-deflection",
        include_str!("../problems/sprung-link-min-tip-deflection.toml"),
    ),
    (
        "stepped-cantilever-10",
        include_str!("../problems/stepped-cantilever-10.toml"),
    ),
    (
        "svanberg-cantilever-5",
        include_str!("../problems/svanberg-cantilever-5.toml"),
    ),
    (
        "tube-max-f1-diameter-and-wall",
        include_str!("../problems/tube-max-f1-diameter-and-wall.toml"),
    ),
];

/// The best objectives known for the quality suite's problems (`bench --suite thesis`),
/// with how each was found.
pub const THESIS_SUITE_BEST_KNOWN: &str = include_str!("../problems/suites/thesis-best-known.csv");

/// The text of the shipped problem `name` (file stem).
pub fn problem_text(name: &str) -> Option<&'static str> {
    PROBLEMS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
