//! The mutation engine of the format fuzz tests (issue 11 item 9): a fixed-seed generator, the
//! hostile values, and one mutation of a text (a number replaced, or a line deleted). Shared by
//! `crates/scenario/tests/format_fuzz.rs` and `crates/cli/tests/format_fuzz.rs`.
#![allow(dead_code)]

/// xorshift64*: a fixed, dependency-free stream.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Values a mutation writes in place of a number of a TOML or CSV file.
pub const HOSTILE: &[&str] = &[
    "0",
    "-1",
    "-0.5",
    "1e-13",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "9007199254740993",
    "99999999999999999999",
    "0.0",
    "1",
    "2",
    "1e5",
    "\"x\"",
    "[]",
    "true",
];

/// Values a mutation writes in place of a number of a JSON file.
pub const JSON_HOSTILE: &[&str] = &[
    "0", "-1", "1e308", "-1e308", "1e999", "null", "\"x\"", "[]", "1.5",
];

/// Byte ranges of the numbers in `text` (digits with an optional sign, point and exponent).
pub fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_digit() || b".eE_+-".contains(&b[j])) {
                j += 1;
            }
            out.push((s, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// One mutation of `text`: a number replaced by a hostile value, or a line deleted.
pub fn mutate(text: &str, rng: &mut Rng, hostile: &[&str]) -> String {
    let nums = numbers(text);
    if nums.is_empty() || rng.below(5) == 0 {
        let lines: Vec<&str> = text.lines().collect();
        let k = rng.below(lines.len().max(1));
        return lines
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != k)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n");
    }
    let (s, e) = nums[rng.below(nums.len())];
    format!(
        "{}{}{}",
        &text[..s],
        hostile[rng.below(hostile.len())],
        &text[e..]
    )
}

/// Mutations per file: `IMPADM_FUZZ_ROUNDS`, default 40 (the longer mode: set it higher).
pub fn rounds() -> usize {
    std::env::var("IMPADM_FUZZ_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
}
