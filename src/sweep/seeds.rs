//! Random streams. Each run's seed is the first output of ChaCha8 keyed by the master seed on the
//! stream numbered by the run's global index (a counter-based split: no two runs share a stream, and
//! no run's numbers depend on the thread, shard or order that computes it). Within a run, each kind of
//! randomness has its own ChaCha8 stream keyed by the run's seed.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    Parameters = 1,
    Initial = 2,
    Navigation = 3,
    Execution = 4,
}

/// The seed of run `run` under master seed `master`.
pub fn run_seed(master: u64, run: u64) -> u64 {
    let mut g = ChaCha8Rng::seed_from_u64(master);
    g.set_stream(run);
    g.next_u64()
}

/// The generator of one kind of randomness of the run with seed `run_seed`.
pub fn stream(run_seed: u64, which: Stream) -> ChaCha8Rng {
    let mut g = ChaCha8Rng::seed_from_u64(run_seed);
    g.set_stream(which as u64);
    g
}
