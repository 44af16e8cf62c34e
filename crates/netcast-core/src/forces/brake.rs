//! The tether brake (paper section 2.4, eq. 11).
//!
//! The friction brake in the release mechanism acts on `M_N`, the last tether node
//! outside it, with
//!
//! ```text
//! F = -f_b r_NM / |r_NM|      (N)
//! ```
//!
//! where `r_NM = r_M - r_N` points from the fixed node `N` (at the launcher) to
//! `M_N`. It acts only while the tether pays out (`r_NM . v_M > 0`) and while the
//! spread area lies in the window `[area_min, area_max]` times the design area
//! (default 20% to 60%). Its power `-F . v_M = f_b (e . v_M) > 0` is dissipated.

use glam::DVec3;

/// Brake settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeLaw {
    /// Brake force f_b, N (0 = free payout).
    pub force: f64,
    /// Lower end of the area window, fraction of A_d.
    pub area_min: f64,
    /// Upper end of the area window, fraction of A_d.
    pub area_max: f64,
}

impl BrakeLaw {
    /// Brake force on `M_N`, N, given `r_NM` (m), `M_N`'s velocity (m/s) and the
    /// spread area as a fraction of the design area.
    ///
    /// ```
    /// use glam::DVec3;
    /// use netcast_core::forces::brake::BrakeLaw;
    /// let b = BrakeLaw { force: 2.0, area_min: 0.2, area_max: 0.6 };
    /// let r = DVec3::Z * 3.0;
    /// assert_eq!(b.force_on(r, DVec3::Z, 0.4), DVec3::Z * -2.0); // paying out, in window
    /// assert_eq!(b.force_on(r, -DVec3::Z, 0.4), DVec3::ZERO);    // reeling back
    /// assert_eq!(b.force_on(r, DVec3::Z, 0.7), DVec3::ZERO);     // outside the window
    /// ```
    #[inline]
    pub fn force_on(&self, r_nm: DVec3, v_m: DVec3, area_fraction: f64) -> DVec3 {
        if self.force == 0.0 || area_fraction < self.area_min || area_fraction > self.area_max {
            return DVec3::ZERO;
        }
        let l = r_nm.length();
        if l == 0.0 || r_nm.dot(v_m) <= 0.0 {
            return DVec3::ZERO;
        }
        r_nm * (-self.force / l)
    }
}
