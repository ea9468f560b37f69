//! One row of a run's trace, and its CSV form: the same for `pneuservo sim --csv` and
//! `pneuservo log export`.

use std::fmt::Write;

/// Everything a trace row holds; true-state columns are NaN where no simulator ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    pub t_s: f64,
    pub x_ref_m: f64,
    /// Measured position x1, m.
    pub x_m: f64,
    /// Estimated velocity x2, m/s.
    pub v_m_s: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub u_v: f64,
    pub u1_v: f64,
    pub u2_v: f64,
    pub u_unsat_v: f64,
    pub friction_hat_n: f64,
    pub s1_m: f64,
    pub s2_m_s: f64,
    pub s3_n: f64,
    pub x_true_m: f64,
    pub v_true_m_s: f64,
    pub friction_true_n: f64,
    /// The supply pressure the law's B used (p̂_s when `controller.adapt_supply`), Pa absolute.
    pub supply_hat_pa: f64,
    /// The law's M (M̂ when `controller.adapt_mass`), kg.
    pub mass_hat_kg: f64,
    /// The scale of F_st and F_cl the LuGre models ran with (θ̂_F when `controller.adapt_friction`).
    pub friction_scale_hat: f64,
    /// The Kalman filter's d̂, the force its model does not explain, N (0 from other estimators).
    pub disturbance_hat_n: f64,
    /// The bristle-state filter's friction F_fr(v̂, ŵ), which the compensator takes where the map
    /// is steep, N (NaN without `estimator.kalman_bristle_state`).
    pub filter_friction_hat_n: f64,
}

/// The CSV header, columns in the order [`TraceRow::write_csv`] writes them.
pub const CSV_HEADER: &str =
    "t_s,x_ref_m,x_m,v_m_s,p1_pa,p2_pa,u_v,friction_hat_n,x_true_m,v_true_m_s,friction_true_n,u1_v,u2_v,u_unsat_v,s1_m,s2_m_s,s3_n,supply_hat_pa,mass_hat_kg,friction_scale_hat,disturbance_hat_n,filter_friction_hat_n";

/// The names of the columns of [`CSV_HEADER`], in the order of [`TraceRow::values`] (the
/// Parquet export's float columns).
pub const COLUMNS: [&str; 22] = [
    "t_s",
    "x_ref_m",
    "x_m",
    "v_m_s",
    "p1_pa",
    "p2_pa",
    "u_v",
    "friction_hat_n",
    "x_true_m",
    "v_true_m_s",
    "friction_true_n",
    "u1_v",
    "u2_v",
    "u_unsat_v",
    "s1_m",
    "s2_m_s",
    "s3_n",
    "supply_hat_pa",
    "mass_hat_kg",
    "friction_scale_hat",
    "disturbance_hat_n",
    "filter_friction_hat_n",
];

/// The CSV text of a run: the header, then one line per row. `pneuservo sim --csv` and
/// `pneuservo log export` both write exactly this, so their files can be compared byte for byte.
pub fn to_csv<'a>(rows: impl IntoIterator<Item = &'a TraceRow>) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for row in rows {
        row.write_csv(&mut out);
    }
    out
}

impl TraceRow {
    /// The row's values in the order of [`COLUMNS`].
    pub fn values(&self) -> [f64; COLUMNS.len()] {
        [
            self.t_s,
            self.x_ref_m,
            self.x_m,
            self.v_m_s,
            self.p1_pa,
            self.p2_pa,
            self.u_v,
            self.friction_hat_n,
            self.x_true_m,
            self.v_true_m_s,
            self.friction_true_n,
            self.u1_v,
            self.u2_v,
            self.u_unsat_v,
            self.s1_m,
            self.s2_m_s,
            self.s3_n,
            self.supply_hat_pa,
            self.mass_hat_kg,
            self.friction_scale_hat,
            self.disturbance_hat_n,
            self.filter_friction_hat_n,
        ]
    }

    /// Appends the row and a newline; floats in Rust's shortest round-trip form.
    pub fn write_csv(&self, out: &mut String) {
        for (i, v) in self.values().iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            // Debug is the shortest round-trip form, with an exponent for very small or large values.
            // Writing to a String cannot fail.
            let _ = write!(out, "{v:?}");
        }
        out.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_through_the_csv() {
        let row = TraceRow {
            t_s: 0.00116,
            x_ref_m: 0.1 + 0.2,
            x_m: 1.0 / 3.0,
            v_m_s: -1e-300,
            p1_pa: 123456.789,
            p2_pa: f64::NAN,
            u_v: 2.5,
            u1_v: 5.0,
            u2_v: 0.0,
            u_unsat_v: 1e10,
            friction_hat_n: -0.0,
            s1_m: 1e-17,
            s2_m_s: 0.0,
            s3_n: 0.0,
            x_true_m: 0.0,
            v_true_m_s: 0.0,
            friction_true_n: 0.0,
            supply_hat_pa: 5e5,
            mass_hat_kg: 0.5,
            friction_scale_hat: 1.0,
            disturbance_hat_n: -2.5,
            filter_friction_hat_n: f64::NAN,
        };
        let mut s = String::new();
        row.write_csv(&mut s);
        let fields: Vec<&str> = s.trim_end().split(',').collect();
        assert_eq!(fields.len(), CSV_HEADER.split(',').count());
        assert_eq!(COLUMNS.join(","), CSV_HEADER);
        assert_eq!(fields[1].parse::<f64>().expect("f64").to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(fields[2].parse::<f64>().expect("f64").to_bits(), (1.0f64 / 3.0).to_bits());
        assert_eq!(fields[3].parse::<f64>().expect("f64").to_bits(), (-1e-300f64).to_bits());
        assert_eq!(fields[5], "NaN");
    }
}
