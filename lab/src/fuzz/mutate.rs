//! Mutations of a seed file, the kinds that found this project's parser bugs: flipped bits,
//! ranges cut, repeated or spliced in from another seed, numbers swapped for extremes, a line
//! repeated thousands of times (deep nesting), brackets left open, the file cut short.

use rand::Rng;
use rand::rngs::SmallRng;

/// Numbers that break size arithmetic, parsers and floating point.
const EXTREMES: &[&str] = &[
    "0", "-1", "-0", "1", "4000000000", "4294967295", "4294967296", "18446744073709551615", "99999999999999999999999", "1e308", "-1e308",
    "1e-320", "3.5e38", "nan", "NaN", "inf", "-inf", "1e15", "0.0000001", "2147483648",
];

/// Bytes a parser treats specially.
const SPECIAL: &[u8] = b"{}()[]:,\n\r\t \0'\"=-+.eE#";

/// One to four random mutations of `seed`, `other` a second seed for splicing.
pub fn mutate(seed: &[u8], other: &[u8], rng: &mut SmallRng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        mutate_once(&mut bytes, other, rng);
    }
    bytes
}

fn random_range(length: usize, rng: &mut SmallRng) -> (usize, usize) {
    if length == 0 {
        return (0, 0);
    }
    let start = rng.random_range(0..length);
    let span = rng.random_range(1..=(length - start).min(256));
    (start, start + span)
}

fn mutate_once(bytes: &mut Vec<u8>, other: &[u8], rng: &mut SmallRng) {
    let length = bytes.len();
    match rng.random_range(0..9) {
        0 if length > 0 => {
            let at = rng.random_range(0..length);
            bytes[at] ^= 1 << rng.random_range(0..8);
        }
        1 => {
            let (start, end) = random_range(length, rng);
            bytes.drain(start..end);
        }
        2 => {
            let (start, end) = random_range(length, rng);
            let copy = bytes[start..end].to_vec();
            let at = rng.random_range(0..=length);
            bytes.splice(at..at, copy);
        }
        3 => replace_number(bytes, rng),
        4 => {
            let at = rng.random_range(0..=length);
            let count = rng.random_range(1..=16);
            let inserted: Vec<u8> = (0..count).map(|_| SPECIAL[rng.random_range(0..SPECIAL.len())]).collect();
            bytes.splice(at..at, inserted);
        }
        5 => repeat_line(bytes, rng),
        6 if length > 0 => bytes.truncate(rng.random_range(0..length)),
        7 if !other.is_empty() => {
            let (start, end) = random_range(other.len(), rng);
            let at = rng.random_range(0..=length);
            bytes.splice(at..at, other[start..end].iter().copied());
        }
        _ => {
            let at = rng.random_range(0..=length);
            let depth = rng.random_range(1..=64);
            bytes.splice(at..at, std::iter::repeat_n(b"{[(".as_slice()[rng.random_range(0..3)], depth));
        }
    }
}

/// Swaps one run of digits (with its sign, point and exponent) for an extreme.
fn replace_number(bytes: &mut Vec<u8>, rng: &mut SmallRng) {
    let digits: Vec<usize> = bytes.iter().enumerate().filter(|(_, b)| b.is_ascii_digit()).map(|(i, _)| i).collect();
    if digits.is_empty() {
        return;
    }
    let at = digits[rng.random_range(0..digits.len())];
    let part_of_number = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E');
    let mut start = at;
    while start > 0 && part_of_number(bytes[start - 1]) {
        start -= 1;
    }
    let mut end = at;
    while end < bytes.len() && part_of_number(bytes[end]) {
        end += 1;
    }
    let extreme = EXTREMES[rng.random_range(0..EXTREMES.len())];
    bytes.splice(start..end, extreme.bytes());
}

/// Repeats one line up to 20,000 times in place (a JOINT line gives nesting that deep).
fn repeat_line(bytes: &mut Vec<u8>, rng: &mut SmallRng) {
    let starts: Vec<usize> = std::iter::once(0).chain(bytes.iter().enumerate().filter(|(_, b)| **b == b'\n').map(|(i, _)| i + 1)).filter(|&i| i < bytes.len()).collect();
    if starts.is_empty() {
        return;
    }
    let start = starts[rng.random_range(0..starts.len())];
    let end = bytes[start..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| start + i + 1);
    let line = bytes[start..end].to_vec();
    // At most about 2 MB of repeats, so that one case stays a fraction of a second.
    let copies = [2, 10, 100, 1000, 20_000][rng.random_range(0..5)].min(2_000_000 / line.len().max(1));
    let repeated: Vec<u8> = line.iter().copied().cycle().take(line.len() * copies).collect();
    bytes.splice(start..start, repeated);
}
