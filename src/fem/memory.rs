//! Memory estimates, so that a model too large for the machine is refused before anything
//! of its size is allocated.
//!
//! The figures were measured as peak resident memory of `linkopt` on the thesis link:
//! about 4.9 kB per element for `analyse` (three payload cases, four modes, cantilever and
//! hub) and 8 kB per element for `optimise` (the design problem's two systems, the QP and
//! its factorisation); each further mode costs the subspace iteration's seven
//! n × 2·modes blocks. The estimate adds half again as margin.

/// Bytes per element that do not depend on the mode count (measured 8 kB, with margin).
const BYTES_PER_ELEMENT: f64 = 12_000.0;
/// Bytes per element and mode: 7 blocks × 2 vectors per mode × 2 DOFs × 8 bytes, with
/// margin.
const BYTES_PER_ELEMENT_MODE: f64 = 400.0;
/// Below this nothing is checked: every machine has it.
const ALWAYS_AVAILABLE: f64 = 256.0 * 1024.0 * 1024.0;

/// Estimated peak memory in bytes of analysing and optimising a link of `n_elements`
/// elements with `modes` modes (as f64: element counts near `usize::MAX` must not
/// overflow the estimate itself).
pub fn estimate_bytes(n_elements: usize, modes: usize) -> f64 {
    let n = n_elements as f64;
    let dofs = 2.0 * n;
    let mut bytes = n * (BYTES_PER_ELEMENT + BYTES_PER_ELEMENT_MODE * modes as f64);
    // The dense eigensolver, where a request covers most of the spectrum: four dense
    // matrices of the model's size.
    if 2.0 * modes as f64 + 4.0 >= dofs {
        bytes += 4.0 * 8.0 * dofs * dofs;
    }
    bytes
}

/// The memory the machine can give now: `MemAvailable` of /proc/meminfo where there is
/// one; `None` where it cannot be told.
pub fn available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// `Err(reason)` when a model of this size would need more memory than is available.
pub fn check_model_size(n_elements: usize, modes: usize) -> Result<(), String> {
    check_need(estimate_bytes(n_elements, modes), |need, have| {
        format!(
            "{n_elements} elements would need about {need} of memory, more than the {have} \
             this machine has available"
        )
    })
}

/// `Err(refusal(need, available))`, both in words, when `need` bytes exceed the memory
/// the machine has available now (never below [`ALWAYS_AVAILABLE`], nor where it cannot
/// be told).
fn check_need(need: f64, refusal: impl FnOnce(&str, &str) -> String) -> Result<(), String> {
    if need <= ALWAYS_AVAILABLE {
        return Ok(());
    }
    match available_bytes() {
        Some(have) if need > have => Err(refusal(&human(need), &human(have))),
        _ => Ok(()),
    }
}

/// Bytes each payload case of an optimisation adds, beyond its elements (its model's
/// fixed parts), with margin.
const BYTES_PER_CASE: f64 = 10_000.0;
/// Bytes each case adds per element: its own system, modes and sensitivities. Measured
/// as peak resident memory of `optimise`: 78 kB a case at 20 elements (1000 to 10,000
/// cases), 300 kB at 100 elements; the constant takes half again.
const BYTES_PER_CASE_ELEMENT: f64 = 5_000.0;

/// Estimated peak memory in bytes of optimising a link of `n_elements` over `cases`
/// payload cases.
pub fn estimate_cases_bytes(n_elements: usize, modes: usize, cases: usize) -> f64 {
    let n = n_elements as f64;
    estimate_bytes(n_elements, modes) + cases as f64 * (BYTES_PER_CASE + BYTES_PER_CASE_ELEMENT * n)
}

/// `Err(reason)` when optimising over this many cases would need more memory than is
/// available.
pub fn check_case_count(n_elements: usize, modes: usize, cases: usize) -> Result<(), String> {
    let need = estimate_cases_bytes(n_elements, modes, cases);
    check_need(need, |need, have| {
        format!(
            "{cases} payload cases of {n_elements} elements would need about {need} of memory \
             to optimise, more than the {have} this machine has available: sample the payload \
             range more coarsely"
        )
    })
}

/// Bytes in kB, MB, GB or TB (powers of 1000), three significant digits.
pub fn human(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if v >= 1000.0 {
        return format!("{bytes:.2e} B");
    }
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {}", units[u])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_grow_with_size_and_never_overflow() {
        assert!(estimate_bytes(20, 4) < ALWAYS_AVAILABLE);
        assert!(estimate_bytes(10_000_000, 4) > 1e11);
        assert!(estimate_bytes(usize::MAX, 4).is_finite());
        assert!(check_model_size(20, 4).is_ok());
        assert!(check_model_size(usize::MAX, 4)
            .unwrap_err()
            .contains("would need about"));
        assert_eq!(human(1.5e11), "150 GB");
        // Measured: 10,000 cases of 20 elements peaked at 811 MB.
        let ten_thousand = estimate_cases_bytes(20, 4, 10_000);
        assert!(ten_thousand > 811e6 && ten_thousand < 2.0 * 811e6);
        assert!(check_case_count(20, 4, 3).is_ok());
        assert!(check_case_count(20, 4, usize::MAX)
            .unwrap_err()
            .contains("payload cases"));
    }
}
