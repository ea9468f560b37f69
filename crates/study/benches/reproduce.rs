//! Wall time of the whole reproduction (280 runs), median of 3.
//! `cargo bench -p pneuservo-study --bench reproduce`

fn main() -> anyhow::Result<()> {
    let mut walls = Vec::new();
    let mut cycles = 0;
    for _ in 0..3 {
        let r = pneuservo_study::reproduce::run_all()?;
        walls.push(r.wall_s);
        cycles = r.cycles;
    }
    walls.sort_by(f64::total_cmp);
    let median = walls[walls.len() / 2];
    println!(
        "reproduce: {} cycles, wall median {median:.2} s (runs: {:?}), {:.0} cycles/s on {} threads",
        cycles,
        walls.iter().map(|w| (w * 100.0).round() / 100.0).collect::<Vec<_>>(),
        cycles as f64 / median,
        rayon::current_num_threads()
    );
    Ok(())
}
