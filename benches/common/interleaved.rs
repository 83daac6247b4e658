//! A ratio of two timings that survives this kind of machine's drift in speed.

/// The median over `rounds` of the time of `calls` calls of `new` over that of `old`, run in
/// turn (the machine's speed drifts within minutes; interleaving cancels the drift), printed
/// with its quartiles. Returns the median.
pub fn interleaved(what: &str, calls: usize, rounds: usize, old: &dyn Fn(), new: &dyn Fn()) -> f64 {
    let time = |f: &dyn Fn()| {
        let start = std::time::Instant::now();
        for _ in 0..calls {
            f();
        }
        start.elapsed().as_secs_f64()
    };
    let mut ratios: Vec<f64> = (0..rounds).map(|_| time(new) / time(old)).collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "{what}, interleaved: median ratio {:.4} (quartiles {:.4}–{:.4})",
        ratios[rounds / 2],
        ratios[rounds / 4],
        ratios[3 * rounds / 4]
    );
    ratios[rounds / 2]
}
