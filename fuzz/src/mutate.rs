//! The stable fuzzer's mutations: a seeded, deterministic generator of inputs from a corpus.
//! Byte-level (bit flips, interesting values, chunk insert/delete/duplicate, splicing) for
//! every target, and token-level for text (lines, numbers, dictionary tokens, deep nesting).

/// A small, fast, seeded generator (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }

    /// One of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    /// True with probability 1/n.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }
}

const INTERESTING_U64: &[u64] = &[
    0,
    1,
    2,
    3,
    4,
    7,
    8,
    16,
    0x7F,
    0x80,
    0xFF,
    0x100,
    0x7FFF,
    0x8000,
    0xFFFF,
    0x1_0000,
    0x7FFF_FFFF,
    0x8000_0000,
    0xFFFF_FFFF,
    0x1_0000_0000,
    0x7FFF_FFFF_FFFF_FFFF,
    0x8000_0000_0000_0000,
    u64::MAX,
    u64::MAX - 1,
];

/// Numbers to put in place of a number in text.
const INTERESTING_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "255",
    "256",
    "-129",
    "65536",
    "4294967295",
    "4294967296",
    "-2147483649",
    "9223372036854775807",
    "18446744073709551616",
    "-9223372036854775809",
    "1e309",
    "-1e309",
    "1e-320",
    "1e38",
    "3.5e38",
    "NaN",
    "nan",
    "inf",
    "-inf",
    ".inf",
    "-.inf",
    ".nan",
    "0.0000001",
    "99999999",
    "1000000000",
    ".5",
    "1.",
    "0x10",
    "1_000",
    "+1",
    "--1",
    "1e",
    "",
];

/// Tokens that mean something in one of the formats (JSON, YAML, XML, BVH, VLM answers,
/// launch substitutions) or that trip up byte/char index arithmetic.
const DICTIONARY: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ":",
    ",",
    "\"",
    "'",
    "\\",
    "\n",
    "\r\n",
    "\t",
    " ",
    "- ",
    "  ",
    "#",
    "null",
    "true",
    "false",
    "~",
    "&a ",
    "*a",
    "<<: *a",
    "!!binary ",
    "!!str ",
    "? ",
    "| ",
    "> ",
    "---\n",
    "...\n",
    "%YAML 1.2\n",
    "<",
    ">",
    "/>",
    "</",
    "<link name=\"a\">",
    "</link>",
    "<collision>",
    "<box size=\"1 1 1\"/>",
    "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "&amp;",
    "&#0;",
    "&#x110000;",
    "&unknown;",
    "$(",
    "$(var rate)",
    "$(env HOME)",
    "$(env NOPE default)",
    "$(dirname)",
    "$(find x)",
    ")",
    ">>>",
    "<<<",
    ">>>1<<<",
    "(",
    "start(",
    "stop(",
    "skip()",
    "end(",
    "**",
    "```",
    "Label:",
    "Pixel:",
    "Position:",
    "Facing:",
    "Direction:",
    "Distance:",
    "Force:",
    "Target Point:",
    "target:",
    "by:",
    "at:",
    "Key Joints:",
    "Interaction Type:",
    "Motion Caption:",
    "Use Inverse Kinematic:",
    "yes",
    "no",
    "deg",
    "°",
    "m",
    "cm",
    "ROOT",
    "JOINT",
    "End Site",
    "OFFSET",
    "CHANNELS",
    "MOTION",
    "Frames:",
    "Frame Time:",
    "HIERARCHY",
    "Xrotation",
    "Yrotation",
    "Zrotation",
    "Xposition",
    "then",
    "and",
    "while",
    "finally",
    "after",
    "sit",
    "touch",
    "lie",
    "lift",
    "İ",
    "ẞ",
    "ﬃ",
    "Σ",
    "ǅ",
    "é",
    "𝔘",
    "\u{0}",
    "\u{feff}",
    "\u{200b}",
    "\u{fffd}",
    "\u{10ffff}",
    "ros__parameters:",
    "/**:",
    "launch:",
    "node:",
    "arg:",
    "param:",
    "remap:",
    "pkg:",
    "exec:",
    "name:",
    "from:",
    "to:",
    "value:",
    "default:",
    "namespace:",
    "respawn:",
    "mission",
    "prompt",
    "object",
    "type",
    "hand",
    "objects",
    "floor",
    "urdf",
    "size",
    "position",
    "yaw",
    "parent",
];

/// Interesting little-endian values for binary formats (lengths, counts, sizes).
fn interesting_bytes(rng: &mut Rng) -> Vec<u8> {
    let v = *rng.pick(INTERESTING_U64);
    match rng.below(4) {
        0 => vec![v as u8],
        1 => (v as u16).to_le_bytes().to_vec(),
        2 => (v as u32).to_le_bytes().to_vec(),
        _ => v.to_le_bytes().to_vec(),
    }
}

fn range(rng: &mut Rng, len: usize, max: usize) -> (usize, usize) {
    let start = rng.below(len + 1);
    let n = 1 + rng.below(max.min(len - start.min(len)).max(1));
    (start, (start + n).min(len))
}

/// One byte-level mutation of `data`; `other` is another corpus input to splice from.
fn mutate_bytes(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let len = data.len();
    match rng.below(12) {
        0 if len > 0 => {
            let i = rng.below(len);
            data[i] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            let i = rng.below(len);
            data[i] = rng.next() as u8;
        }
        2 if len > 0 => {
            let i = rng.below(len);
            data[i] = data[i].wrapping_add((rng.below(33) as u8).wrapping_sub(16));
        }
        3 => {
            let v = interesting_bytes(rng);
            let i = rng.below(len + 1);
            let end = (i + v.len()).min(len);
            data.splice(i..end, v);
        }
        4 => {
            let n = 1 + rng.below(16);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            let i = rng.below(len + 1);
            data.splice(i..i, bytes);
        }
        5 if len > 0 => {
            let (a, b) = range(rng, len, 1 + len / 4);
            data.drain(a..b);
        }
        6 if len > 0 => {
            let (a, b) = range(rng, len, 256);
            let copy = data[a..b].to_vec();
            let at = rng.below(len + 1);
            data.splice(at..at, copy);
        }
        7 if !other.is_empty() => {
            // Splice: a prefix of this input, a suffix of the other.
            let cut = rng.below(len + 1);
            let from = rng.below(other.len());
            data.truncate(cut);
            data.extend_from_slice(&other[from..]);
        }
        8 if !other.is_empty() && len > 0 => {
            let (a, b) = range(rng, other.len(), 512);
            let at = rng.below(len);
            let end = (at + (b - a)).min(len);
            data.splice(at..end, other[a..b].iter().copied());
        }
        9 if len > 0 => {
            data.truncate(rng.below(len));
        }
        10 if len > 1 => {
            let (a, b) = (rng.below(len), rng.below(len));
            data.swap(a, b);
        }
        _ if len > 0 => {
            // A chunk repeated many times: long lists, big counts, blow-ups.
            let (a, b) = range(rng, len, 64);
            let copy = data[a..b].to_vec();
            let times = 2 + rng.below(500);
            let at = rng.below(len + 1);
            let rep: Vec<u8> = copy
                .iter()
                .copied()
                .cycle()
                .take(copy.len() * times)
                .collect();
            data.splice(at..at, rep);
        }
        _ => data.push(rng.next() as u8),
    }
}

/// Spans of ASCII digits (with sign, point and exponent) in `data`.
fn numbers(data: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < data.len() {
        if data[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && data[start - 1] == b'-' {
                start -= 1;
            }
            while i < data.len() && (data[i].is_ascii_digit() || matches!(data[i], b'.' | b'e')) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Line spans (each with its newline) of `data`.
fn lines(data: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &b) in data.iter().enumerate() {
        if b == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < data.len() {
        out.push((start, data.len()));
    }
    out
}

/// A word (letters, digits, `_`) from `data`, for inserting tokens the corpus uses.
fn some_word(rng: &mut Rng, data: &[u8]) -> Option<Vec<u8>> {
    if data.is_empty() {
        return None;
    }
    let mut i = rng.below(data.len());
    while i < data.len() && !data[i].is_ascii_alphanumeric() {
        i += 1;
    }
    let start = i;
    while i < data.len() && (data[i].is_ascii_alphanumeric() || data[i] == b'_') {
        i += 1;
    }
    (i > start).then(|| data[start..i].to_vec())
}

/// One token-level mutation of text.
fn mutate_text(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let len = data.len();
    match rng.below(10) {
        0 | 1 => {
            let nums = numbers(data);
            if nums.is_empty() {
                return mutate_bytes(rng, data, other);
            }
            let (a, b) = *rng.pick(&nums);
            let replacement = if rng.one_in(3) {
                // A bigger or negated version of the same number.
                let mut s = data[a..b].to_vec();
                match rng.below(3) {
                    0 => s.extend_from_slice(b"000000"),
                    1 => s.insert(0, b'-'),
                    _ => s.extend_from_slice(b"e30"),
                }
                s
            } else {
                rng.pick(INTERESTING_NUMBERS).as_bytes().to_vec()
            };
            data.splice(a..b, replacement);
        }
        2 | 3 => {
            let token = rng.pick(DICTIONARY).as_bytes().to_vec();
            let at = char_boundary(data, rng.below(len + 1));
            data.splice(at..at, token);
        }
        4 => {
            let ls = lines(data);
            if ls.is_empty() {
                return mutate_bytes(rng, data, other);
            }
            let (a, b) = *rng.pick(&ls);
            data.drain(a..b);
        }
        5 => {
            let ls = lines(data);
            if ls.is_empty() {
                return mutate_bytes(rng, data, other);
            }
            let (a, b) = *rng.pick(&ls);
            let line = data[a..b].to_vec();
            let repeat = rng.one_in(4);
            let times = if repeat { 1 + rng.below(200) } else { 1 };
            let at = rng.pick(&ls).0;
            let rep: Vec<u8> = line
                .iter()
                .copied()
                .cycle()
                .take(line.len() * times)
                .collect();
            data.splice(at..at, rep);
        }
        6 => {
            // A line of the other input, in place of or beside one of this.
            let ours = lines(data);
            let theirs = lines(other);
            if ours.is_empty() || theirs.is_empty() {
                return mutate_bytes(rng, data, other);
            }
            let (a, b) = *rng.pick(&ours);
            let (c, d) = *rng.pick(&theirs);
            let line = other[c..d].to_vec();
            if rng.one_in(2) {
                data.splice(a..b, line);
            } else {
                data.splice(a..a, line);
            }
        }
        7 => {
            // Deep nesting in the format's own brackets.
            let (open, close): (&[u8], &[u8]) = *rng.pick(&[
                (&b"["[..], &b"]"[..]),
                (b"{\"a\":", b"}"),
                (b"- ", b""),
                (b"<a>", b"</a>"),
                (b"{a: ", b"}"),
                (b"(", b")"),
                (b"$(var ", b")"),
                (b"\n  ", b""),
            ]);
            let deep = rng.one_in(4);
            let depth = 1 + rng.below(if deep { 20_000 } else { 300 });
            let at = char_boundary(data, rng.below(len + 1));
            let mut nest = open.repeat(depth);
            if rng.one_in(2) {
                nest.extend(close.repeat(depth));
            }
            data.splice(at..at, nest);
        }
        8 => {
            if let Some(word) = some_word(rng, other).or_else(|| some_word(rng, data)) {
                let at = char_boundary(data, rng.below(len + 1));
                data.splice(at..at, word);
            }
        }
        _ => {
            // Swap two lines.
            let ls = lines(data);
            if ls.len() < 2 {
                return mutate_bytes(rng, data, other);
            }
            let (a, b) = *rng.pick(&ls);
            let (c, d) = *rng.pick(&ls);
            if b <= c {
                let first = data[a..b].to_vec();
                let second = data[c..d].to_vec();
                data.splice(c..d, first);
                data.splice(a..b, second);
            }
        }
    }
}

fn char_boundary(data: &[u8], mut at: usize) -> usize {
    while at < data.len() && (data[at] & 0xC0) == 0x80 {
        at += 1;
    }
    at
}

/// A new input: a corpus input with 1 to 8 stacked mutations, at most `max_len` bytes.
pub fn mutate(rng: &mut Rng, corpus: &[Vec<u8>], text: bool, max_len: usize) -> Vec<u8> {
    let mut data = corpus[rng.below(corpus.len())].clone();
    let other = &corpus[rng.below(corpus.len())];
    let many = rng.one_in(4);
    let n = 1 + rng.below(if many { 8 } else { 3 });
    for _ in 0..n {
        if text && !rng.one_in(3) {
            mutate_text(rng, &mut data, other);
        } else {
            mutate_bytes(rng, &mut data, other);
        }
        if data.len() > max_len {
            data.truncate(max_len);
        }
    }
    data
}

/// A copy of an MCAP file with every stored CRC set to 0 ("not computed"), so that mutated
/// files reach the record parser rather than stopping at a CRC mismatch. Records are walked
/// as `bag::reader::verify_crcs` walks them; whatever does not parse is left as it is.
pub fn zero_mcap_crcs(data: &[u8]) -> Vec<u8> {
    let mut out = data.to_vec();
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    if !out.starts_with(MAGIC) {
        return out;
    }
    let mut pos = MAGIC.len();
    while pos + 9 <= out.len() {
        let op = out[pos];
        let len = u64::from_le_bytes(out[pos + 1..pos + 9].try_into().expect("8 bytes"));
        let body = pos + 9;
        let Some(end) = usize::try_from(len)
            .ok()
            .and_then(|l| body.checked_add(l))
            .filter(|&e| e <= out.len())
        else {
            break;
        };
        let zero = |out: &mut Vec<u8>, at: usize| {
            if at + 4 <= end {
                out[at..at + 4].fill(0);
            }
        };
        match op {
            0x06 => zero(&mut out, body + 24), // chunk: uncompressed CRC
            0x0F => zero(&mut out, body),      // data end: data section CRC
            0x02 => zero(&mut out, body + 16), // footer: summary CRC
            0x07 | 0x08 => {}                  // message index, chunk index
            _ => {}
        }
        pos = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_inputs() {
        let corpus = vec![
            b"{\"a\": [1, 2.5, -3]}\n".to_vec(),
            b"x: 1\ny: [a, b]\n".to_vec(),
        ];
        let run = |seed| {
            let mut rng = Rng::new(seed);
            (0..200)
                .map(|_| mutate(&mut rng, &corpus, true, 1 << 16))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        assert!(run(7).iter().all(|d| d.len() <= 1 << 16));
    }
}
