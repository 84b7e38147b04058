//! Every fuzz target's body (`fuzz/bodies.rs`, the same functions `cargo fuzz` runs) on its
//! committed corpus (`fuzz/corpus/<target>/`) and on a fixed set of mutations of it: byte
//! changes, cuts, repeated lines and the extreme numbers that found bugs before (frame
//! 4294967295, u64::MAX, negative, NaN, 1e309). A panic in any of them fails the test. Longer,
//! coverage-guided runs: `scripts/fuzz.sh SECONDS`.

#[path = "../../fuzz/bodies.rs"]
mod bodies;

use std::path::Path;

type Body = fn(&[u8]);

const TARGETS: &[(&str, Body)] = &[
    ("mot", bodies::mot),
    ("cvat", bodies::cvat),
    ("json", bodies::json),
    ("params", bodies::params),
    ("eval", bodies::eval),
    ("frames", bodies::frames),
];

/// Mutations per corpus file.
const MUTATIONS: usize = 2000;

const TOKENS: &[&str] = &[
    "4294967295",
    "18446744073709551615",
    "-1",
    "0",
    "NaN",
    "1e309",
    "..",
    ",",
    "\n",
    "---\n",
    "\"",
    "<",
    "/>",
    "}",
];

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(5) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] = b"0123456789,.-\n x"[rng.below(16)];
            }
            1 => {
                let end = (at + rng.below(40)).min(v.len());
                v.drain(at..end);
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                v.splice(at..at, t.iter().copied());
            }
            3 => {
                // Repeat the line the position falls in.
                let start = v[..at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let end = v[at..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(v.len(), |i| at + i + 1);
                let line = v[start..end].to_vec();
                v.splice(start..start, line);
            }
            _ => {
                // Replace the number the position falls in with an extreme one.
                let digit = |b: &u8| b.is_ascii_digit();
                let start = v[..at].iter().rposition(|b| !digit(b)).map_or(0, |i| i + 1);
                let end = v[at..]
                    .iter()
                    .position(|b| !digit(b))
                    .map_or(v.len(), |i| at + i);
                let t = TOKENS[rng.below(6)].as_bytes();
                v.splice(start..end, t.iter().copied());
            }
        }
    }
    v
}

fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
        .collect()
}

#[test]
fn every_fuzz_target_survives_its_corpus_and_mutations_of_it() {
    for &(target, body) in TARGETS {
        let files = corpus(target);
        assert!(!files.is_empty(), "fuzz/corpus/{target} has no seed");
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        for (name, seed) in &files {
            body(seed);
            for k in 0..MUTATIONS {
                let input = mutate(&mut rng, seed);
                let outcome = std::panic::catch_unwind(|| body(&input));
                assert!(
                    outcome.is_ok(),
                    "{target}: mutation {k} of {name} panicked on input {:?}",
                    String::from_utf8_lossy(&input)
                );
            }
        }
    }
}

/// The mutations reach the code: some mutated evaluation inputs still parse and score (a
/// mutator that only produced garbage would test nothing beyond the parsers' first check).
#[test]
fn mutated_evaluation_inputs_still_score() {
    use trafficscope::ground_truth::mot;
    let mut rng = Rng(7);
    let (_, seed) = &corpus("eval")[0];
    let mut scored = 0;
    for _ in 0..200 {
        let input = mutate(&mut rng, seed);
        let text = String::from_utf8_lossy(&input).into_owned();
        let rest = text.split_once('\n').map_or("", |(_, r)| r);
        let (gt, pred) = rest.split_once("\n---\n").unwrap_or((rest, ""));
        let p = Path::new("f");
        if let (Ok(g), Ok(q)) = (
            mot::parse_ground_truth(p, gt, None),
            mot::parse_predictions(p, pred),
        ) {
            if trafficscope::eval::evaluate(&g, &q, &Default::default()).is_ok() {
                scored += 1;
            }
        }
    }
    assert!(scored >= 10, "only {scored} of 200 mutated inputs scored");
}
