//! Random streams. Each run's seed is the first output of ChaCha8 keyed by the master seed on the
//! stream numbered by the run's global index (a counter-based split: no two runs share a stream, and
//! no run's numbers depend on the thread, shard or order that computes it). Within a run, each kind of
//! randomness has its own generator (xoshiro256++, fast enough to draw nine normals a burn), seeded by a
//! SplitMix64 hash of the run's seed and the kind.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_chacha::ChaCha8Rng;

/// The generator of one kind of randomness within a run.
pub type RunRng = Xoshiro256PlusPlus;

/// The kinds of randomness in a run, each on its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Initial state errors.
    Initial = 2,
    /// Navigation errors.
    Navigation = 3,
    /// Burn execution errors.
    Execution = 4,
    /// A navigation sensor's angle biases.
    SensorBias = 5,
}

/// The seed of run `run` under master seed `master`.
pub fn run_seed(master: u64, run: u64) -> u64 {
    RunSeeds::new(master).seed(run)
}

/// Run seeds under one master seed: ChaCha8Rng keyed by the master seed, set to the run's stream,
/// and its first output, computed as that one block of ChaCha8 rather than the four a
/// `ChaCha8Rng` computes at a time (and keyed once, not once a run).
#[derive(Clone, Copy, Debug)]
pub struct RunSeeds {
    key: [u32; 8],
}

impl RunSeeds {
    /// The run seeds under master seed `master`.
    pub fn new(master: u64) -> Self {
        let seed = ChaCha8Rng::seed_from_u64(master).get_seed();
        RunSeeds {
            key: std::array::from_fn(|i| {
                u32::from_le_bytes(seed[4 * i..4 * i + 4].try_into().expect("four bytes"))
            }),
        }
    }

    /// ChaCha8's block 0 on stream `run`: words 12 and 13 count blocks, 14 and 15 hold the stream;
    /// the first output is words 0 and 1, low word first.
    #[inline]
    pub fn seed(&self, run: u64) -> u64 {
        let k = self.key;
        let start: [u32; 16] = [
            0x6170_7865,
            0x3320_646e,
            0x7962_2d32,
            0x6b20_6574,
            k[0],
            k[1],
            k[2],
            k[3],
            k[4],
            k[5],
            k[6],
            k[7],
            0,
            0,
            run as u32,
            (run >> 32) as u32,
        ];
        let mut x = start;
        for _ in 0..4 {
            quarter_round(&mut x, 0, 4, 8, 12);
            quarter_round(&mut x, 1, 5, 9, 13);
            quarter_round(&mut x, 2, 6, 10, 14);
            quarter_round(&mut x, 3, 7, 11, 15);
            quarter_round(&mut x, 0, 5, 10, 15);
            quarter_round(&mut x, 1, 6, 11, 12);
            quarter_round(&mut x, 2, 7, 8, 13);
            quarter_round(&mut x, 3, 4, 9, 14);
        }
        let lo = x[0].wrapping_add(start[0]);
        let hi = x[1].wrapping_add(start[1]);
        (u64::from(hi) << 32) | u64::from(lo)
    }
}

#[inline(always)]
fn quarter_round(x: &mut [u32; 16], a: usize, b: usize, c: usize, d: usize) {
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(16);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(12);
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(8);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(7);
}

/// SplitMix64's finalizer: a bijective 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of one kind of randomness of the run with seed `run_seed`.
pub fn stream(run_seed: u64, which: Stream) -> RunRng {
    keyed(run_seed, which as u64)
}

/// The generator of drawn scenario value `param` (its [`crate::manifest::Param::index`]): each
/// drawn value on a stream of its own, so that changing one draw's distribution leaves the others'
/// draws, run by run, unchanged, and the error budget can swap one value's stream alone.
pub fn drawn_stream(run_seed: u64, param: usize) -> RunRng {
    keyed(run_seed, 16 + param as u64)
}

fn keyed(run_seed: u64, kind: u64) -> RunRng {
    let key = mix(run_seed ^ mix(kind.wrapping_mul(0x9e37_79b9_7f4a_7c15)));
    Xoshiro256PlusPlus::seed_from_u64(key)
}
