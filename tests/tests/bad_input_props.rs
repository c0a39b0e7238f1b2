//! Bad input with a fixed budget (fixed case counts and seeds): the same checks the fuzz targets
//! run (`vpf_tests::bad_input`, `fuzz/`), on random bytes, random operations on the firmware
//! node, corrupted frames and mutated scenario files.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::RngSeed;
use vpf_host::sim::scenario::{Scenario, BUILTINS};
use vpf_protocol::HostToMcu;
use vpf_tests::bad_input::frames::{body_of, check_frames};
use vpf_tests::bad_input::node_input::{run_node, template_params};
use vpf_tests::bad_input::scenario_input::{check_scenario, refusal, ScenarioOutcome};

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Values a mutation puts in place of a scenario value.
const TOKENS: [&str; 16] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e300",
    "-1e300",
    "\"text\"",
    "[]",
    "{}",
    "true",
    "18446744073709551616",
    "1e-320",
    "[1, 2, 3]",
    "{ a = 1 }",
    "=",
];

/// A built-in scenario with one line replaced, removed, duplicated or cut short, or a value
/// replaced by a token.
fn mutated_builtin() -> impl Strategy<Value = String> {
    (
        0..BUILTINS.len(),
        any::<prop::sample::Index>(),
        0u8..5,
        prop::sample::select(TOKENS.to_vec()),
        any::<prop::sample::Index>(),
    )
        .prop_map(|(which, line, kind, token, cut)| {
            let text = BUILTINS[which].1;
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            let at = line.index(lines.len());
            match kind {
                0 => {
                    if let Some((key, _)) = lines[at].split_once('=') {
                        lines[at] = format!("{key}= {token}");
                    } else {
                        lines[at] = token.to_string();
                    }
                }
                1 => {
                    lines.remove(at);
                }
                2 => {
                    let copy = lines[at].clone();
                    lines.insert(at, copy);
                }
                3 => lines.insert(at, format!("unknown_key = {token}")),
                _ => {
                    let all = lines.join("\n");
                    let mut end = cut.index(all.len() + 1);
                    while !all.is_char_boundary(end) {
                        end -= 1;
                    }
                    return all[..end].to_string();
                }
            }
            lines.join("\n")
        })
}

proptest! {
    #![proptest_config(config(192, 0x5eed_0001))]

    /// Any bytes as operations on the node (raw bytes, messages with any field values, ticks at
    /// any monotonic times): every tick's wheel command is finite and within the drive limits.
    #[test]
    fn node_output_stays_bounded_on_any_input(data in prop::collection::vec(any::<u8>(), 0..1500)) {
        if let Err(v) = run_node(&data) {
            panic!("{v}");
        }
    }

    /// The same from a configured, started route, so that most operations meet a running
    /// controller.
    #[test]
    fn a_running_node_stays_bounded_on_any_operations(
        template in 0u8..6,
        data in prop::collection::vec(any::<u8>(), 0..1500),
    ) {
        let mut input = vec![1 + 2 * template];
        input.extend_from_slice(&data);
        if let Err(v) = run_node(&input) {
            panic!("{v}");
        }
    }
}

proptest! {
    #![proptest_config(config(1024, 0x5eed_0002))]

    /// Any bytes, in each mode of the frame check (raw frames, bodies framed here, corrupted
    /// valid frames): no panic, no false accept.
    #[test]
    fn frames_are_never_falsely_accepted(mode in 0u8..3, data in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut input = vec![mode];
        input.extend_from_slice(&data);
        if let Err(v) = check_frames(&input) {
            panic!("{v}");
        }
    }

    /// Bodies of real messages with one byte changed: the framing delivers exactly what postcard
    /// reads (or refuses it as an unknown message), and the corrupted frame of a real message is
    /// refused.
    #[test]
    fn mutated_message_bodies_decode_as_postcard_reads_them(
        template in 0u8..6,
        which in 0u8..3,
        at in any::<prop::sample::Index>(),
        value in any::<u8>(),
        flips in prop::collection::vec(any::<u8>(), 1..12),
    ) {
        let msg = match which {
            0 => HostToMcu::Configure(template_params(template)),
            1 => HostToMcu::Hello { protocol_version: u16::from(value), session_id: u32::from(value) },
            _ => HostToMcu::Start,
        };
        let mut body = body_of(&msg).unwrap();
        let i = at.index(body.len());
        body[i] = value;
        let mut input = vec![1u8];
        input.extend_from_slice(&body);
        if let Err(v) = check_frames(&input) {
            panic!("{v}");
        }
        let clean = body_of(&msg).unwrap();
        let mut input = vec![2u8, clean.len() as u8];
        input.extend_from_slice(&clean);
        input.extend_from_slice(&flips);
        if let Err(v) = check_frames(&input) {
            panic!("{v}");
        }
    }
}

proptest! {
    #![proptest_config(config(96, 0x5eed_0003))]

    /// Mutated built-in scenarios: the loader never panics, and every refusal is one line naming
    /// the file and a field.
    #[test]
    fn mutated_scenarios_load_or_are_refused_naming_a_field(text in mutated_builtin()) {
        if let Err(v) = check_scenario(&text) {
            panic!("{v}");
        }
    }
}

#[test]
fn the_mutations_reach_both_outcomes() {
    // A fixed sample of the strategy: some mutations still load, others are refused.
    let mut runner = proptest::test_runner::TestRunner::new(config(1, 0x5eed_0004));
    let (mut built, mut refused) = (0, 0);
    for _ in 0..40 {
        let text = mutated_builtin().new_tree(&mut runner).unwrap().current();
        match check_scenario(&text).unwrap() {
            ScenarioOutcome::Refused => refused += 1,
            _ => built += 1,
        }
    }
    assert!(built > 0 && refused > 0, "built {built}, refused {refused}");
}

#[test]
fn every_file_of_the_bad_corpus_is_refused_by_the_loader_naming_the_file() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bad");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let origin = path.display().to_string();
        let result = Scenario::load(&origin)
            .and_then(|(s, base)| vpf_host::sim::run::World::build(&s, &base).map(|_| ()));
        let e = result.expect_err(&origin);
        if let Err(v) = refusal(&e, &origin) {
            panic!("{v}");
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked}");
}
