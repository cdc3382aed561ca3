//! The 12×12 linear system of eq. 9.48 and its solution: dense elimination and the
//! block elimination the model uses.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Solve A·x = b for a dense N×N system by Gaussian elimination with partial (row)
/// pivoting, on the stack. `None` when a pivot vanishes (singular to working precision).
/// Written out for the fixed size because the generic LU spends more time in its
/// bookkeeping than in the 12×12 arithmetic.
#[must_use]
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook algorithm
pub fn solve_dense<const N: usize>(a: &SMatrix<f64, N, N>, b: &SVector<f64, N>) -> Option<SVector<f64, N>> {
    // Row-major working copy: m[r][c], with the right-hand side in x.
    let mut m = [[0.0f64; N]; N];
    let mut x = [0.0f64; N];
    for r in 0..N {
        for c in 0..N {
            m[r][c] = a[(r, c)];
        }
        x[r] = b[r];
    }
    let scale = a.amax().max(f64::MIN_POSITIVE);
    for k in 0..N {
        let mut piv = k;
        let mut best = m[k][k].abs();
        for r in (k + 1)..N {
            let v = m[r][k].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        if best <= scale * 1e-14 {
            return None;
        }
        if piv != k {
            m.swap(piv, k);
            x.swap(piv, k);
        }
        let inv = 1.0 / m[k][k];
        let row_k = m[k];
        for r in (k + 1)..N {
            let f = m[r][k] * inv;
            if f != 0.0 {
                for c in (k + 1)..N {
                    m[r][c] -= f * row_k[c];
                }
                x[r] -= f * x[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut acc = x[k];
        for c in (k + 1)..N {
            acc -= m[k][c] * x[c];
        }
        x[k] = acc / m[k][k];
    }
    Some(SVector::<f64, N>::from_column_slice(&x))
}

/// The blocks of eq. 9.48:
///
/// ```text
/// ┌ −m_B·S_rCB        0             m_B·T_B       T_B        ┐ ┌ ω̇_B ┐   ┌ B1 ┐
/// │  0            −(M_P+M_F)·S_rCP  (M_P+M_F)·T_P  −T_P       │ │ ω̇_P │ = │ B2 │
/// │  I_B              0             0             −S_rCB·T_B │ │ V̇_C │   │ B3 │
/// └  0              I_P+I_F         0              S_rCP·T_P ┘ └ F_C ┘   └ B4 ┘
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct System948 {
    /// \[kg\] payload mass m_B.
    pub m_b: f64,
    /// \[kg\] canopy mass matrix M_P + M_F.
    pub mass_p: Matrix3<f64>,
    /// [kg·m²] payload inertia I_B.
    pub inertia_b: Matrix3<f64>,
    /// [kg·m²] canopy inertia I_P + I_F.
    pub inertia_p: Matrix3<f64>,
    /// S(r_CB).
    pub s_rcb: Matrix3<f64>,
    /// S(r_CP).
    pub s_rcp: Matrix3<f64>,
    /// T_B (G → payload).
    pub t_b: Matrix3<f64>,
    /// T_P (G → canopy).
    pub t_p: Matrix3<f64>,
    /// [B1, B2, B3, B4].
    pub rhs: [Vector3<f64>; 4],
}

impl System948 {
    /// The assembled 12×12 matrix and right-hand side.
    #[must_use]
    pub fn dense(&self) -> (SMatrix<f64, 12, 12>, SVector<f64, 12>) {
        let mut a = SMatrix::<f64, 12, 12>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-self.m_b * self.s_rcb));
        a.fixed_view_mut::<3, 3>(0, 6).copy_from(&(self.m_b * self.t_b));
        a.fixed_view_mut::<3, 3>(0, 9).copy_from(&self.t_b);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-self.mass_p * self.s_rcp));
        a.fixed_view_mut::<3, 3>(3, 6).copy_from(&(self.mass_p * self.t_p));
        a.fixed_view_mut::<3, 3>(3, 9).copy_from(&(-self.t_p));
        a.fixed_view_mut::<3, 3>(6, 0).copy_from(&self.inertia_b);
        a.fixed_view_mut::<3, 3>(6, 9).copy_from(&(-self.s_rcb * self.t_b));
        a.fixed_view_mut::<3, 3>(9, 3).copy_from(&self.inertia_p);
        a.fixed_view_mut::<3, 3>(9, 9).copy_from(&(self.s_rcp * self.t_p));
        let mut rhs = SVector::<f64, 12>::zeros();
        for (i, b) in self.rhs.iter().enumerate() {
            rhs.fixed_rows_mut::<3>(3 * i).copy_from(b);
        }
        (a, rhs)
    }

    /// Solve the 12×12 system exactly by block elimination of its zero blocks: rows 3–4
    /// give ω̇_B and ω̇_P in terms of F_C, row 1 then gives V̇_C, and row 2 leaves a 3×3
    /// system for F_C. Same solution as dense elimination of [`System948::dense`]
    /// (checked by a test to 1e-10), a fraction of the work. `None` if singular.
    #[must_use]
    pub fn solve(&self) -> Option<[Vector3<f64>; 4]> {
        self.solve_with(&PayloadBlock::new(self.m_b, &self.inertia_b, &self.s_rcb)?)
    }

    /// [`System948::solve`] with the payload's constant block (`m_B`, `I_B`, `S_rCB` are fixed
    /// for a vehicle) computed once beforehand; the same arithmetic, so the same bits.
    #[must_use]
    pub fn solve_with(&self, payload: &PayloadBlock) -> Option<[Vector3<f64>; 4]> {
        let [b1, b2, b3, b4] = self.rhs;
        let inv_ib = payload.inv_inertia_b;
        let inv_ip = self.inertia_p.try_inverse()?;
        let id = Matrix3::identity();
        // Row 3: ω̇_B = I_B⁻¹·(B3 + S_rCB·T_B·F).  Row 4: ω̇_P = I_P⁻¹·(B4 − S_rCP·T_P·F).
        // Row 1: m_B·T_B·V̇ = c1 − (1 − m_B·S_rCB·I_B⁻¹·S_rCB)·T_B·F.
        let c1 = b1 + self.m_b * (self.s_rcb * (inv_ib * b3));
        let k_b = payload.lever_b * self.t_b;
        // Row 2: M·T_P·V̇ + (M·S_rCP·I_P⁻¹·S_rCP − 1)·T_P·F = c2.
        let c2 = b2 + self.mass_p * (self.s_rcp * (inv_ip * b4));
        let l_p = (self.mass_p * (self.s_rcp * inv_ip * self.s_rcp) - id) * self.t_p;
        let g = self.mass_p * self.t_p * self.t_b.transpose() / self.m_b; // M·T_P·T_Bᵀ/m_B
        let f_c = (l_p - g * k_b).try_inverse()? * (c2 - g * c1);
        let dv_c = self.t_b.transpose() * (c1 - k_b * f_c) / self.m_b;
        let dw_b = inv_ib * (b3 + self.s_rcb * (self.t_b * f_c));
        let dw_p = inv_ip * (b4 - self.s_rcp * (self.t_p * f_c));
        let out = [dw_b, dw_p, dv_c, f_c];
        out.iter().all(|v| v.iter().all(|x| x.is_finite())).then_some(out)
    }
}

/// The payload rows of eq. 9.48 that do not change during a flight: I_B⁻¹ and
/// 1 − m_B·S_rCB·I_B⁻¹·S_rCB (see [`System948::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadBlock {
    inv_inertia_b: Matrix3<f64>,
    lever_b: Matrix3<f64>,
}

impl PayloadBlock {
    /// From the payload mass `m_b` \[kg\], inertia `inertia_b` [kg·m²] and S(r_CB). `None` if
    /// the inertia is singular.
    #[must_use]
    pub fn new(m_b: f64, inertia_b: &Matrix3<f64>, s_rcb: &Matrix3<f64>) -> Option<Self> {
        let inv_inertia_b = inertia_b.try_inverse()?;
        let lever_b = Matrix3::identity() - m_b * (s_rcb * inv_inertia_b * s_rcb);
        Some(Self { inv_inertia_b, lever_b })
    }
}
