//! The crate's random streams: ChaCha20 seeded from the scenario's seed, one stream per use.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// The deterministic random stream `stream` of `seed`: independent streams for repeats,
/// verification and so on, identical on every run and thread count.
#[must_use]
pub fn rng_for(seed: u64, stream: u64) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}
