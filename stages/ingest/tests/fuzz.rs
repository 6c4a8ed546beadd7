//! Property test of the reader on mutated bytes: never panics, and every
//! error names the file. Set PROPTEST_CASES for a longer run.
use std::path::Path;

use proptest::prelude::*;
use springwing_ingest::*;

mod common;

fn valid() -> &'static [u8] {
    use std::sync::OnceLock;
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        write_log_to_vec(
            &common::sample_trial(1500),
            &WriteConfig {
                batch: 250,
                chunk_size: 8 << 10,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Set(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    Remove(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let n = valid().len();
    prop_oneof![
        (0..n, 1u8..=255).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (0..n, any::<u8>()).prop_map(|(i, b)| Mutation::Set(i, b)),
        (0..n).prop_map(Mutation::Truncate),
        (0..n, proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, v)| Mutation::Insert(i, v)),
        (0..n, 1usize..64).prop_map(|(i, k)| Mutation::Remove(i, k)),
    ]
}

fn apply(b: &mut Vec<u8>, m: &Mutation) {
    match m {
        Mutation::Flip(i, x) => {
            let n = b.len();
            b[*i % n] ^= x
        }
        Mutation::Set(i, x) => {
            let n = b.len();
            b[*i % n] = *x
        }
        Mutation::Truncate(i) => b.truncate(*i),
        Mutation::Insert(i, v) => {
            let at = (*i).min(b.len());
            b.splice(at..at, v.iter().copied());
        }
        Mutation::Remove(i, k) => {
            let at = (*i).min(b.len());
            let end = (at + k).min(b.len());
            b.drain(at..end);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(3000),
        failure_persistence: None,
        .. ProptestConfig::default()
    })]

    #[test]
    fn reader_survives_mutations(ms in proptest::collection::vec(mutation(), 1..4)) {
        let mut b = valid().to_vec();
        for m in &ms { if !b.is_empty() { apply(&mut b, m) } }
        match read_log_bytes(&b, Path::new("fuzz.mcap")) {
            Ok(t) => { let _ = t.n_samples(); }
            Err(e) => {
                prop_assert_eq!(e.file(), Path::new("fuzz.mcap"));
                prop_assert!(e.to_string().contains("fuzz.mcap"));
            }
        }
    }

    #[test]
    fn reader_survives_random_bytes(b in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let mut v = mcap::MAGIC.to_vec();
        v.extend(b);
        let _ = read_log_bytes(&v, Path::new("fuzz.mcap"));
    }
}
