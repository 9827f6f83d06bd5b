//! `cargo bench`: the micro-benchmarks of rpod_engine::bench (one Kepler propagation, one CW targeting solve,
//! one leg, one run of each maneuver). End-to-end throughput and peers: bench/peers.sh.

fn main() {
    let quick = std::env::args().any(|a| a == "--test");
    for m in rpod_engine::bench::run_all(if quick { 0.05 } else { 0.5 }) {
        println!(
            "{:<22} {:>10.1} ns   {:>8.2} M/s   {}",
            m.name,
            m.ns,
            1e3 / m.ns * m.legs,
            m.unit
        );
    }
}
