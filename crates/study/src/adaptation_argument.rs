//! The report's paragraph on what the online estimates change in the paper's stability argument
//! (its Section 2.4, Eqs. (38)-(43)), with the figures of the design it is written for.

use std::fmt::Write as _;

use pneuservo_core::config::params::Params;
use pneuservo_core::control::supply_estimate;
use pneuservo_core::estimation::mass_estimate;
use pneuservo_core::estimation::friction_scale;

/// `params`: the rig stand-in's designed MSS + LuGre (the default with rig sensors).
pub fn markdown(params: &Params) -> String {
    let b = &params.uncertainty;
    let omega = params.controller.auto.map_or(f64::NAN, |a| a.omega_per_s);
    let f = &params.friction;
    let static_max_n = f.extend.static_force_n.max(f.retract.static_force_n);
    let mut out = String::new();
    let _ = writeln!(out, "## What the online estimates change in the stability argument\n");
    let _ = writeln!(
        out,
        "The paper proves each surface's convergence with G3 = s3²/2, G2 = s2²/2 and G1 = s1²/2 + w̃²/(2 τz) for a plant whose parameters are known up to fixed bounds. The three estimates replace a fixed model value by a bounded, slowly varying one; term by term:\n"
    );
    let _ = writeln!(
        out,
        "- **Supply, in G3 (Eqs. 38-39).** Ġ3 carries (1 − B/B̂)(P − ẋ3d1): the law divides by B(x, p, sign u) at p̂_s, so B/B̂ is the plant's B over the law's. With p̂_s = p_s it is 1 wherever the valve model holds (the argument with λ = 1); while p̂_s converges it is the ratio at the plant's supply over the estimate's, and p̂_s is projected onto the box's {:.1}-{:.1} bar, so λ never exceeds the one of the box's supply range.",
        b.supply_pa[0] / 1e5,
        b.supply_pa[1] / 1e5
    );
    let _ = writeln!(
        out,
        "- **Mass, in G2 (Eqs. 40-41).** The paper covers the mass by τ2 = M_max(θ3/M_min + 2F_st/M_min + γ2). The law runs M̂, projected onto ×{}-×{} of the model, and scales τ2/θ2 by M̂/M so the velocity surface keeps its designed rate: the bound is the paper's with the box's M_max/M_min while M̂ converges, and (M − M̂) ẍ is a disturbance the Kalman filter's d̂ takes once it has.",
        b.mass_scale[0], b.mass_scale[1]
    );
    let _ = writeln!(
        out,
        "- **Friction scale, in G1 and G2 (Eqs. 40-43).** The observer's term −|s1| σ0 w̃²/(τz q) needs q > 0 and τz < 2 α2 σ0/q. With the static map scaled by θ̂_F the observer runs θ̂_F q, positive because θ̂_F is projected onto ×{}-×{}; the τz condition becomes τz < 2 α2 σ0/(θ_max F_st), {} times tighter than the paper's (the design's τz is {:.3} /s). G2's assumption |F̂| ≤ F_st becomes |F̂| ≤ `observer.friction_bound_n` ({:.0} N, above θ_max F_st = {:.0} N). The difference between the plant's map and the observer's enters w̃'s dynamics as a force bounded by |θ − θ̂_F| F_st.",
        b.friction_scale[0],
        b.friction_scale[1],
        b.friction_scale[1],
        params.tau_z_per_s,
        params.observer.friction_bound_n,
        b.friction_scale[1] * static_max_n
    );
    let _ = writeln!(
        out,
        "\nWhat is not proven: the estimates are least-squares fits of measured signals (the pressures' charging, the Kalman filter's d̂), not update laws derived from G1-G3, so there is no composite Lyapunov function for the adaptive loop. What holds is certainty equivalence with projection (no estimate leaves the box) and a separation of time scales: the estimates forget over {} s (supply) and {} s (mass, friction scale), against the loop's 1/ω = {:.0} ms (ω = τ1/θ1 = {:.1} /s), so the loop sees slowly varying parameters, and dead zones (|v̂| < {} m/s for the mass and the friction scale, too little charging for the supply) keep noise from moving them at rest. The design judges each vertex of the box with the estimates converged there (B at the vertex's supply, M̂ at its mass, the observers on its map); the way there is not judged but measured: the law without the supply estimate limit-cycles at 7-8 bar, so at such a vertex the loop relies on p̂_s converging (0.5-5 s) before the cycle grows, which the tables above and the drift runs test.\n",
        supply_estimate::MEMORY_S,
        mass_estimate::MEMORY_S.max(friction_scale::MEMORY_S),
        1e3 / omega,
        omega,
        friction_scale::MIN_SPEED_M_S
    );
    out
}
