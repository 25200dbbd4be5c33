//! Combinatorial check of a surface-group relator given as plain data: a word in the
//! generators, letter `k + 1` for generator `k` and `−(k + 1)` for its inverse.
use crate::check::Check;

/// `relation_word_balanced`: the boundary word of a fundamental domain of a closed genus-g
/// surface cut along `n_generators = 2g` loops crosses every generator exactly once in each
/// direction, so it has length `2·n_generators` and each letter `±(k+1)` occurs once. The
/// value is the number of letters `k` whose `+k`/`−k` counts are not `(1, 1)`, plus the
/// length defect; it must be 0.
pub fn word_balanced(word: &[i32], n_generators: usize) -> Check {
    let mut plus = vec![0usize; n_generators];
    let mut minus = vec![0usize; n_generators];
    let mut foreign = 0usize;
    for &l in word {
        let k = l.unsigned_abs() as usize;
        if l == 0 || k > n_generators {
            foreign += 1;
        } else if l > 0 {
            plus[k - 1] += 1;
        } else {
            minus[k - 1] += 1;
        }
    }
    let unbalanced = (0..n_generators).filter(|&k| plus[k] != 1 || minus[k] != 1).count();
    let len_defect = (word.len() as f64 - 2.0 * n_generators as f64).abs();
    Check::at_most(
        "relation_word_balanced",
        unbalanced as f64 + len_defect + foreign as f64,
        0.0,
        format!("boundary word {word:?} over {n_generators} generators (each once in each direction, length {})", 2 * n_generators),
    )
    .because("combinatorial: the boundary of a fundamental domain crosses every generator edge once each way (count, must be 0)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_words_pass_and_broken_ones_fail() {
        assert!(word_balanced(&[1, 2, -1, -2], 2).pass);
        assert!(word_balanced(&[4, 2, -4, 3, -1, -3, 1, -2], 4).pass);
        assert!(!word_balanced(&[1, 2, -1, 2], 2).pass);
        assert!(!word_balanced(&[1, 2, -1], 2).pass);
        assert!(!word_balanced(&[1, 3, -1, -3], 2).pass);
    }
}
