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
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut columns: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (r, c) in entries {
            columns[c].push(r);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for col in &mut columns {
            col.sort_unstable();
            col.dedup();
            row_idx.extend_from_slice(col);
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
