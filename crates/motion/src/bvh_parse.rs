//! A small BVH parser: the hierarchy (names, offsets, channels, end sites) and the motion
//! table. Written for bibo rather than taken from `bvh_anim`, which panics on some
//! malformed hierarchies, splits joint names at `:` (losing Mixamo's `mixamorig:Hips`), and
//! rejects the common off-by-one `Frames:` count.
//!
//! When the `Frames:` count disagrees with the motion data, the data decides (exporters
//! often write a count one off); a partial last frame is an error.

/// A channel of a BVH joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Translation along X.
    PositionX,
    /// Translation along Y.
    PositionY,
    /// Translation along Z.
    PositionZ,
    /// Rotation about X (degrees).
    RotationX,
    /// Rotation about Y (degrees).
    RotationY,
    /// Rotation about Z (degrees).
    RotationZ,
}

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhJoint {
    /// Name as written (prefixes such as `mixamorig:` kept).
    pub name: String,
    /// Parent index (joints are in file order, parents first).
    pub parent: Option<usize>,
    /// Offset from the parent, in file units.
    pub offset: [f64; 3],
    /// Offset of the end site, for leaf joints that have one.
    pub end_site: Option<[f64; 3]>,
    /// The joint's channels with their column in a motion frame.
    pub channels: Vec<(Channel, usize)>,
}

/// A parsed BVH file.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhFile {
    /// The hierarchy, parents before children.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Channel values per frame.
    pub frames: Vec<Vec<f64>>,
}

/// Deepest hierarchy accepted (guards the recursive parser against hostile files).
const MAX_DEPTH: usize = 128;

struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn next(&mut self) -> Result<(usize, &'a str), String> {
        let t = self
            .items
            .get(self.pos)
            .copied()
            .ok_or_else(|| "unexpected end of file".to_string())?;
        self.pos += 1;
        Ok(t)
    }

    fn peek(&self) -> Option<&'a str> {
        self.items.get(self.pos).map(|t| t.1)
    }

    fn expect(&mut self, word: &str) -> Result<(), String> {
        let (line, t) = self.next()?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            Err(format!("line {line}: expected `{word}`, found `{t}`"))
        }
    }

    fn number(&mut self) -> Result<f64, String> {
        let (line, t) = self.next()?;
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("line {line}: expected a number, found `{t}`"))
    }

    fn vector(&mut self) -> Result<[f64; 3], String> {
        Ok([self.number()?, self.number()?, self.number()?])
    }
}

/// Longest frame time read, s. Resampling to 20 fps makes `frames × frame time × 20` poses,
/// so a huge frame time turned a 9 KB file into a 10^14-byte allocation.
pub const MAX_FRAME_TIME: f64 = 1.0;

/// Parses BVH text; the error says what is wrong and on which line.
pub fn parse(text: &str) -> Result<BvhFile, String> {
    let items = text
        .lines()
        .enumerate()
        .flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t)))
        .collect();
    let mut tokens = Tokens { items, pos: 0 };
    tokens.expect("HIERARCHY")?;
    tokens.expect("ROOT")?;
    let mut joints = Vec::new();
    let mut columns = 0usize;
    parse_joint(&mut tokens, &mut joints, None, &mut columns, 0)?;
    tokens.expect("MOTION")?;
    tokens.expect("Frames:")?;
    let declared = tokens.number()?;
    tokens.expect("Frame")?;
    tokens.expect("Time:")?;
    let frame_time = tokens.number()?;
    if frame_time <= 0.0 {
        return Err(format!("frame time {frame_time} is not positive"));
    }
    if frame_time > MAX_FRAME_TIME {
        return Err(format!(
            "frame time {frame_time} s is longer than {MAX_FRAME_TIME} s (BVH files use 1/120 to 1/24 s)"
        ));
    }
    let mut values = Vec::new();
    while tokens.peek().is_some() {
        values.push(tokens.number()?);
    }
    if columns == 0 {
        return Err("the hierarchy has no channels".into());
    }
    if values.len() % columns != 0 {
        return Err(format!(
            "{} motion values do not make whole frames of {columns} channels (declared {declared} frames)",
            values.len()
        ));
    }
    let frames = values.chunks(columns).map(<[f64]>::to_vec).collect();
    Ok(BvhFile {
        joints,
        frame_time,
        frames,
    })
}

fn parse_joint(
    tokens: &mut Tokens<'_>,
    joints: &mut Vec<BvhJoint>,
    parent: Option<usize>,
    columns: &mut usize,
    depth: usize,
) -> Result<(), String> {
    if depth > MAX_DEPTH {
        return Err(format!("hierarchy deeper than {MAX_DEPTH} joints"));
    }
    let (_, name) = tokens.next()?;
    tokens.expect("{")?;
    tokens.expect("OFFSET")?;
    let offset = tokens.vector()?;
    let index = joints.len();
    joints.push(BvhJoint {
        name: name.to_string(),
        parent,
        offset,
        end_site: None,
        channels: Vec::new(),
    });
    if tokens
        .peek()
        .is_some_and(|t| t.eq_ignore_ascii_case("CHANNELS"))
    {
        tokens.next()?;
        let (line, n) = tokens.next()?;
        let n: usize = n
            .parse()
            .map_err(|_| format!("line {line}: channel count `{n}` is not a number"))?;
        for _ in 0..n {
            let (line, c) = tokens.next()?;
            let channel = match c.to_ascii_lowercase().as_str() {
                "xposition" => Channel::PositionX,
                "yposition" => Channel::PositionY,
                "zposition" => Channel::PositionZ,
                "xrotation" => Channel::RotationX,
                "yrotation" => Channel::RotationY,
                "zrotation" => Channel::RotationZ,
                _ => return Err(format!("line {line}: unknown channel `{c}`")),
            };
            joints[index].channels.push((channel, *columns));
            *columns += 1;
        }
    }
    loop {
        let (line, t) = tokens.next()?;
        match t {
            "}" => return Ok(()),
            t if t.eq_ignore_ascii_case("JOINT") => {
                parse_joint(tokens, joints, Some(index), columns, depth + 1)?
            }
            t if t.eq_ignore_ascii_case("End") => {
                tokens.expect("Site")?;
                tokens.expect("{")?;
                tokens.expect("OFFSET")?;
                joints[index].end_site = Some(tokens.vector()?);
                tokens.expect("}")?;
            }
            other => {
                return Err(format!(
                    "line {line}: unexpected `{other}` in joint `{name}`"
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\nROOT mixamorig:Hips\n{\n OFFSET 0 1 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT mixamorig:Spine\n {\n  OFFSET 0 0.1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 0.2 0\n  }\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.05\n1 2 3 4 5 6 7 8 9\n0 0 0 0 0 0 0 0 0\n";

    #[test]
    fn parses_names_channels_and_frames() {
        let bvh = parse(TINY).unwrap();
        assert_eq!(bvh.joints.len(), 2);
        assert_eq!(bvh.joints[0].name, "mixamorig:Hips");
        assert_eq!(bvh.joints[1].parent, Some(0));
        assert_eq!(bvh.joints[1].end_site, Some([0.0, 0.2, 0.0]));
        assert_eq!(bvh.joints[1].channels[0], (Channel::RotationZ, 6));
        // Two data lines although one frame is declared: the data decides.
        assert_eq!(bvh.frames.len(), 2);
        assert_eq!(bvh.frames[0][8], 9.0);
        assert_eq!(bvh.frame_time, 0.05);
    }

    #[test]
    fn regression_huge_frame_time_is_an_error_not_an_abort() {
        // Found by the bvh fuzzer: "Frame Time: 4294967296" made load_bvh allocate 10^14
        // bytes for the resampled clip (an abort).
        for huge in ["4294967296", "1e300", "1.5"] {
            let bad = TINY.replace("Frame Time: 0.05", &format!("Frame Time: {huge}"));
            let err = parse(&bad).unwrap_err();
            assert!(err.contains("longer than 1 s"), "{huge}: {err}");
        }
        assert!(parse(&TINY.replace("Frame Time: 0.05", "Frame Time: 1")).is_ok());
    }

    #[test]
    fn malformed_files_are_errors_not_panics() {
        for (bad, why) in [
            ("", "end of file"),
            ("HIERARCHY\nROOT\n", "end of file"),
            (
                "HIERARCHY\nROOT Hips\n{\n OFFSET 0 x 0\n}",
                "line 4: expected a number",
            ),
            (
                "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Wrotation\n}",
                "unknown channel",
            ),
            (&TINY.replace("7 8 9\n0", "7 8\n0"), "whole frames"),
            (
                &TINY.replace("Frame Time: 0.05", "Frame Time: 0"),
                "not positive",
            ),
        ] {
            let err = parse(bad).unwrap_err();
            assert!(err.contains(why), "{bad:?}: {err}");
        }
        let deep = format!(
            "HIERARCHY\nROOT a\n{}",
            "{ OFFSET 0 0 0 JOINT b\n".repeat(200)
        );
        assert!(parse(&deep).unwrap_err().contains("deeper"));
    }
}
