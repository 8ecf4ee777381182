//! The assembled matrices of the track: K, M and C on one compressed-row pattern.
//!
//! The element routines give their matrices as triplets (`Entry`, both triangles);
//! `SymPattern::from_entries` sums them into one pattern shared by the three matrices,
//! built once. The solvers of the analysis read it (`analysis::band`,
//! `analysis::sparse_cholesky`); the model itself solves nothing.

/// One entry of an element matrix, before assembly.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    pub row: usize,
    pub col: usize,
    pub k: f64,
    pub m: f64,
    pub c: f64,
}

/// Full (both triangles) compressed-row storage of K, M and C on one pattern.
#[derive(Clone, Debug)]
pub struct SymPattern {
    pub n: usize,
    pub row_ptr: Vec<usize>,
    pub col: Vec<u32>,
    pub k: Vec<f64>,
    pub m: Vec<f64>,
    pub c: Vec<f64>,
}

impl SymPattern {
    /// Assemble from entries (duplicates are summed). Entries are given for both
    /// triangles by the element routines (they add full symmetric element matrices).
    pub fn from_entries(n: usize, entries: &[Entry]) -> Self {
        let mut rows: Vec<Vec<(usize, f64, f64, f64)>> = vec![Vec::new(); n];
        for e in entries {
            rows[e.row].push((e.col, e.k, e.m, e.c));
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        let (mut k, mut m, mut c) = (Vec::new(), Vec::new(), Vec::new());
        row_ptr.push(0);
        for r in rows.iter_mut() {
            r.sort_by_key(|e| e.0);
            let mut last: Option<usize> = None;
            for &(j, kv, mv, cv) in r.iter() {
                if last == Some(j) {
                    let l = col.len() - 1;
                    k[l] += kv;
                    m[l] += mv;
                    c[l] += cv;
                } else {
                    col.push(j as u32);
                    k.push(kv);
                    m.push(mv);
                    c.push(cv);
                    last = Some(j);
                }
            }
            row_ptr.push(col.len());
        }
        SymPattern {
            n,
            row_ptr,
            col,
            k,
            m,
            c,
        }
    }

    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// Value of one matrix at (i, j), 0 if outside the pattern (for tests).
    pub fn get(&self, which: Which, i: usize, j: usize) -> f64 {
        let v = match which {
            Which::K => &self.k,
            Which::M => &self.m,
            Which::C => &self.c,
        };
        for p in self.row_ptr[i]..self.row_ptr[i + 1] {
            if self.col[p] as usize == j {
                return v[p];
            }
        }
        0.0
    }

    /// `y = A x` for one of the matrices.
    pub fn mul(&self, which: Which, x: &[f64], y: &mut [f64]) {
        let v = match which {
            Which::K => &self.k,
            Which::M => &self.m,
            Which::C => &self.c,
        };
        for i in 0..self.n {
            let mut s = 0.0;
            for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                s += v[p] * x[self.col[p] as usize];
            }
            y[i] = s;
        }
    }

    /// Largest relative asymmetry |A_ij - A_ji| / max|A| over the three matrices.
    pub fn max_asymmetry(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for which in [Which::K, Which::M, Which::C] {
            let v = match which {
                Which::K => &self.k,
                Which::M => &self.m,
                Which::C => &self.c,
            };
            let scale = v.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1e-300);
            for i in 0..self.n {
                for p in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col[p] as usize;
                    let d = (v[p] - self.get(which, j, i)).abs() / scale;
                    worst = worst.max(d);
                }
            }
        }
        worst
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    K,
    M,
    C,
}
