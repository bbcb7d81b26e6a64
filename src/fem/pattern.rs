//! Compressed-column sparsity patterns built once and refilled per design.

/// A compressed sparse column pattern with sorted, unique row indices in each column.
#[derive(Clone, Debug)]
pub struct CscPattern {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
}

/// Marker for a clique entry that is not stored (the lower triangle of an upper pattern).
pub const NOT_STORED: usize = usize::MAX;

impl CscPattern {
    /// Pattern of an `n × n` matrix holding the given (row, column) entries.
    ///
    /// The entries are counted per column and placed in one array (no vector per column),
    /// then each column is sorted and its repeats dropped.
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let entries: Vec<(usize, usize)> = entries.into_iter().collect();
        let mut start = vec![0usize; n + 1];
        for &(_, c) in &entries {
            start[c + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut rows = vec![0usize; entries.len()];
        for &(r, c) in &entries {
            rows[next[c]] = r;
            next[c] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(entries.len());
        col_ptr.push(0);
        for c in 0..n {
            let column = &mut rows[start[c]..start[c + 1]];
            column.sort_unstable();
            let mut last = None;
            for &r in column.iter() {
                if last != Some(r) {
                    row_idx.push(r);
                    last = Some(r);
                }
            }
            col_ptr.push(row_idx.len());
        }
        CscPattern {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Position of entry (row, col) in the value array, if stored.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (start, end) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[start..end]
            .binary_search(&row)
            .ok()
            .map(|k| start + k)
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Value slots of the dense block `dofs × dofs` (row-major), with [`NOT_STORED`] for
    /// entries the pattern does not hold.
    pub fn block_slots(&self, dofs: &[usize]) -> Vec<usize> {
        let mut slots = Vec::with_capacity(dofs.len() * dofs.len());
        for &r in dofs {
            for &c in dofs {
                slots.push(self.slot(r, c).unwrap_or(NOT_STORED));
            }
        }
        slots
    }
}
