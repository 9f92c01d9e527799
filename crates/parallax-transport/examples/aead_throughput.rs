//! How fast ring (the crypto provider under rustls and Zenoh's TLS link) seals TLS-sized
//! records on this CPU: 1 MiB in 16 KiB records, AES-256-GCM, AES-128-GCM and
//! ChaCha20-Poly1305, median of 200 rounds on one thread. The floor under what TLS can cost
//! per megabyte (docs/network-results.md, *Where TLS's time goes on loopback*).
//!
//! ```sh
//! taskset -c 1 cargo run --release -p parallax-transport --example aead_throughput
//! ```

use std::time::Instant;

use ring::aead::CHACHA20_POLY1305;
use ring::aead::{Aad, Algorithm, LessSafeKey, Nonce, UnboundKey, AES_128_GCM, AES_256_GCM};

const RECORD_BYTES: usize = 16 * 1024;
const RECORDS: u64 = 64;
const ROUNDS: usize = 200;

fn median_us_per_mib(alg: &'static Algorithm) -> Result<f64, ring::error::Unspecified> {
    let key = LessSafeKey::new(UnboundKey::new(alg, &vec![7u8; alg.key_len()])?);
    let mut record = vec![1u8; RECORD_BYTES];
    let mut times_us = Vec::with_capacity(ROUNDS);
    for _ in 0..ROUNDS {
        let start = Instant::now();
        for seq in 0..RECORDS {
            let mut nonce = [0u8; 12];
            nonce[4..].copy_from_slice(&seq.to_be_bytes());
            let tag = key.seal_in_place_separate_tag(
                Nonce::assume_unique_for_key(nonce),
                Aad::empty(),
                &mut record,
            )?;
            std::hint::black_box(&tag);
        }
        times_us.push(start.elapsed().as_secs_f64() * 1e6);
    }
    times_us.sort_by(f64::total_cmp);
    Ok(times_us[ROUNDS / 2])
}

fn main() -> Result<(), ring::error::Unspecified> {
    println!("ring seal, 1 MiB in 16 KiB records, median of {ROUNDS} rounds, one thread");
    for (name, alg) in [
        ("AES-256-GCM", &AES_256_GCM),
        ("AES-128-GCM", &AES_128_GCM),
        ("ChaCha20-Poly1305", &CHACHA20_POLY1305),
    ] {
        let us = median_us_per_mib(alg)?;
        println!(
            "{name:<18} {us:7.1} µs per MiB = {:.2} GB/s",
            (RECORDS as f64 * RECORD_BYTES as f64) / us / 1e3
        );
    }
    Ok(())
}
