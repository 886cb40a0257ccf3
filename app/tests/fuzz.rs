//! The readers of every file Mason reads, fuzzed on stable Rust: mutated from the corpus, none
//! panics, and every refusal names the file.

use mason::fuzz::{Answer, Target, answer, fuzz};

/// Mutated files tried per reader: a few seconds in all.
const RUNS: usize = 3000;

#[test]
fn no_reader_panics_on_a_mutated_file_and_every_refusal_names_it() {
    for target in Target::ALL {
        let tally = fuzz(target, RUNS, 2020);
        assert_eq!(tally.tried, RUNS);
        assert!(
            tally.panics.is_empty(),
            "{target:?} panicked: {:#?}",
            tally.panics
        );
        assert!(
            tally.unnamed.is_empty(),
            "{target:?} refusals that do not name {}: {:#?}",
            target.file_name(),
            tally.unnamed
        );
        // The mutations reach both sides of the reader.
        assert!(tally.refused > 0, "{target:?}: {tally:?}");
        assert!(tally.read + tally.invalid > 0, "{target:?}: {tally:?}");
    }
}

#[test]
fn the_corpus_reads_clean() {
    for target in Target::ALL {
        for text in target.corpus() {
            assert_eq!(answer(target, &text), Answer::Read, "{target:?}");
        }
    }
}
