//! One seeded generator per run, split per subsystem, so that adding draws in one subsystem never
//! changes another's sequence.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator every random draw of a run comes from.
pub type RunRng = ChaCha8Rng;

/// A generator for `subsystem` derived from the run seed. The same seed and name always give the
/// same sequence, on every platform.
pub fn subsystem_rng(run_seed: u64, subsystem: &str) -> RunRng {
    // FNV-1a of the name, mixed with the seed through SplitMix64: stable and platform independent.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in subsystem.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    ChaCha8Rng::seed_from_u64(splitmix64(run_seed ^ hash))
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn same_seed_and_name_give_the_same_sequence() {
        let a: Vec<u32> = subsystem_rng(7, "pattern").random_iter().take(8).collect();
        let b: Vec<u32> = subsystem_rng(7, "pattern").random_iter().take(8).collect();
        assert_eq!(a, b);
    }

    #[test]
    fn subsystems_and_seeds_are_independent() {
        let a: Vec<u32> = subsystem_rng(7, "pattern").random_iter().take(8).collect();
        let b: Vec<u32> = subsystem_rng(7, "noise").random_iter().take(8).collect();
        let c: Vec<u32> = subsystem_rng(8, "pattern").random_iter().take(8).collect();
        assert_ne!(a, b);
        assert_ne!(a, c);
    }
}
