//! Random streams. Each run's seed is the first output of ChaCha8 keyed by the master seed on the
//! stream numbered by the run's global index (a counter-based split: no two runs share a stream, and
//! no run's numbers depend on the thread, shard or order that computes it). Within a run, each kind of
//! randomness has its own generator (xoshiro256++, fast enough to draw nine normals a burn), seeded by a
//! SplitMix64 hash of the run's seed and the kind.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator of one kind of randomness within a run.
pub type RunRng = Xoshiro256PlusPlus;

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

/// SplitMix64's finalizer: a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of one kind of randomness of the run with seed `run_seed`.
pub fn stream(run_seed: u64, which: Stream) -> RunRng {
    let key = mix(run_seed ^ mix((which as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)));
    Xoshiro256PlusPlus::seed_from_u64(key)
}
