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

/// The text of the shipped problem `name` (file stem).
pub fn problem_text(name: &str) -> Option<&'static str> {
    PROBLEMS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
