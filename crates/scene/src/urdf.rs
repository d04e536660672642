//! URDF for objects and walls: one link of named boxes (collision and visual alike), and the
//! way back from such a file to the boxes. Box sizes are full extents, as URDF defines them.

use crate::catalog::DYNAMIC_DENSITY;
use crate::floor::wall_boxes;
use bibo_core::scene::{BoxPart, SceneObject};
use std::path::Path;
use urdf_rs::{Collision, Geometry, Inertia, Inertial, Link, Mass, Pose, Robot, Vec3, Visual};

/// Name of the single link of every URDF written here.
pub const LINK_NAME: &str = "base_link";

/// Shortest decimal that reads back as the same f32, so files stay readable.
fn num(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

fn v3(v: [f32; 3]) -> Vec3 {
    Vec3(v.map(num))
}

fn boxed(name: &str, center: [f32; 3], yaw: f32, size: [f32; 3]) -> (Visual, Collision) {
    let origin = Pose {
        xyz: v3(center),
        rpy: v3([0.0, 0.0, yaw]),
    };
    let geometry = Geometry::Box { size: v3(size) };
    (
        Visual {
            name: Some(name.to_string()),
            origin: origin.clone(),
            geometry: geometry.clone(),
            material: None,
        },
        Collision {
            name: Some(name.to_string()),
            origin,
            geometry,
        },
    )
}

/// Mass (at 50 kg/m³) and inertia about the centre of mass of a set of boxes.
fn inertial(parts: &[BoxPart]) -> Inertial {
    let masses: Vec<f32> = parts
        .iter()
        .map(|p| DYNAMIC_DENSITY * p.size[0] * p.size[1] * p.size[2])
        .collect();
    let total: f32 = masses.iter().sum();
    let com: [f32; 3] = std::array::from_fn(|k| {
        parts
            .iter()
            .zip(&masses)
            .map(|(p, m)| p.center[k] * m)
            .sum::<f32>()
            / total
    });
    let mut i = [0.0f32; 6]; // xx, yy, zz, xy, xz, yz
    for (p, &m) in parts.iter().zip(&masses) {
        let [sx, sy, sz] = p.size;
        let d = [
            p.center[0] - com[0],
            p.center[1] - com[1],
            p.center[2] - com[2],
        ];
        // Box inertia about its centre plus the parallel-axis shift to the common centre.
        i[0] += m * (sy * sy + sz * sz) / 12.0 + m * (d[1] * d[1] + d[2] * d[2]);
        i[1] += m * (sx * sx + sz * sz) / 12.0 + m * (d[0] * d[0] + d[2] * d[2]);
        i[2] += m * (sx * sx + sy * sy) / 12.0 + m * (d[0] * d[0] + d[1] * d[1]);
        i[3] -= m * d[0] * d[1];
        i[4] -= m * d[0] * d[2];
        i[5] -= m * d[1] * d[2];
    }
    Inertial {
        origin: Pose {
            xyz: v3(com),
            rpy: Vec3([0.0; 3]),
        },
        mass: Mass { value: num(total) },
        inertia: Inertia {
            ixx: num(i[0]),
            iyy: num(i[1]),
            izz: num(i[2]),
            ixy: num(i[3]),
            ixz: num(i[4]),
            iyz: num(i[5]),
        },
    }
}

fn robot(name: &str, boxes: Vec<(Visual, Collision)>, inertial: Inertial) -> Robot {
    let (visual, collision) = boxes.into_iter().unzip();
    Robot {
        name: name.to_string(),
        version: None,
        links: vec![Link {
            name: LINK_NAME.to_string(),
            inertial,
            visual,
            collision,
        }],
        joints: vec![],
        materials: vec![],
    }
}

/// The URDF of one object, in its own frame; dynamic objects carry their mass and inertia.
pub fn object_urdf(o: &SceneObject) -> Result<String, String> {
    let boxes = o
        .parts
        .iter()
        .map(|p| boxed(&p.name, p.center, 0.0, p.size))
        .collect();
    let inertial = if o.dynamic {
        inertial(&o.parts)
    } else {
        Inertial::default()
    };
    urdf_rs::write_to_string(&robot(&o.name, boxes, inertial)).map_err(|e| e.to_string())
}

/// The URDF of the walls around `floor`, in the world frame: one box per floor edge, standing
/// just outside the floor and long enough to close the corners.
pub fn walls_urdf(floor: &[[f32; 2]], height: f32) -> Result<String, String> {
    let boxes = wall_boxes(floor, height)
        .iter()
        .map(|w| boxed(&w.name, w.center, w.yaw, w.size))
        .collect();
    urdf_rs::write_to_string(&robot("walls", boxes, Inertial::default())).map_err(|e| e.to_string())
}

/// One named box of a URDF link, as written: centre, roll-pitch-yaw and full extents.
struct NamedBox {
    name: String,
    center: [f32; 3],
    rpy: [f32; 3],
    size: [f32; 3],
}

/// Deepest element nesting a URDF may have; bibo's files nest 5 deep (robot, link,
/// collision, geometry, box).
pub const MAX_XML_DEPTH: usize = 64;

/// Refuses XML whose elements nest deeper than [`MAX_XML_DEPTH`], naming the line. urdf-rs
/// skips unknown elements recursively, so 20,000 nested `<a>` overflowed a 2 MiB stack (an
/// abort, not an error). Comments, CDATA, declarations and quoted attribute values are
/// skipped; well-formedness is left to urdf-rs.
fn check_depth(text: &str) -> Result<(), String> {
    let bytes = text.as_bytes();
    let (mut depth, mut i) = (0usize, 0usize);
    let line = |at: usize| 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
    let skip_to = |from: usize, end: &str| {
        text[from..]
            .find(end)
            .map_or(bytes.len(), |e| from + e + end.len())
    };
    while let Some(open) = text[i..].find('<').map(|o| i + o) {
        let rest = &text[open..];
        if rest.starts_with("<!--") {
            i = skip_to(open, "-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to(open, "]]>");
        } else if rest.starts_with("<?") {
            i = skip_to(open, "?>");
        } else if rest.starts_with("<!") {
            i = skip_to(open, ">");
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            i = skip_to(open, ">");
        } else {
            // An opening tag: find its '>' outside quoted attribute values.
            let mut quote = None;
            let mut end = bytes.len();
            for (k, &b) in bytes.iter().enumerate().skip(open + 1) {
                match (quote, b) {
                    (Some(q), _) if b == q => quote = None,
                    (Some(_), _) => {}
                    (None, b'"' | b'\'') => quote = Some(b),
                    (None, b'>') => {
                        end = k;
                        break;
                    }
                    _ => {}
                }
            }
            if end < bytes.len() && bytes[end - 1] != b'/' {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(format!(
                        "line {}: elements nested deeper than {MAX_XML_DEPTH} levels",
                        line(open)
                    ));
                }
            }
            i = (end + 1).min(bytes.len());
        }
    }
    Ok(())
}

/// Reads the named boxes of the single link of a URDF file.
fn read_boxes(path: &Path) -> Result<Vec<NamedBox>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    check_depth(&text).map_err(|e| format!("not a readable URDF: {e}"))?;
    let robot =
        urdf_rs::read_from_string(&text).map_err(|e| format!("not a readable URDF: {e}"))?;
    let link = match robot.links.as_slice() {
        [l] => l,
        links => return Err(format!("expected one link, found {}", links.len())),
    };
    if link.collision.is_empty() {
        return Err(format!("link `{}` has no collision boxes", link.name));
    }
    link.collision
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let name = c
                .name
                .clone()
                .ok_or_else(|| format!("collision {i} has no name"))?;
            let Geometry::Box { size } = &c.geometry else {
                return Err(format!("collision `{name}` is not a box"));
            };
            if size.iter().any(|s| !s.is_finite() || *s <= 0.0) {
                return Err(format!("collision `{name}` has a non-positive size"));
            }
            Ok(NamedBox {
                name,
                center: c.origin.xyz.0.map(|v| v as f32),
                rpy: c.origin.rpy.0.map(|v| v as f32),
                size: size.0.map(|v| v as f32),
            })
        })
        .collect()
}

/// Reads the named, axis-aligned boxes back from a URDF written by [`object_urdf`].
pub fn read_parts(path: &Path) -> Result<Vec<BoxPart>, String> {
    read_boxes(path)?
        .into_iter()
        .map(|b| {
            if b.rpy.iter().any(|a| a.abs() > 1e-9) {
                return Err(format!(
                    "collision `{}` is rotated; parts must be axis-aligned",
                    b.name
                ));
            }
            Ok(BoxPart {
                name: b.name,
                center: b.center,
                size: b.size,
            })
        })
        .collect()
}

/// Checks a walls URDF written by [`walls_urdf`]: one link of named boxes, turned about Z only.
pub fn check_walls(path: &Path) -> Result<usize, String> {
    let boxes = read_boxes(path)?;
    if let Some(b) = boxes
        .iter()
        .find(|b| b.rpy[0].abs() > 1e-9 || b.rpy[1].abs() > 1e-9)
    {
        return Err(format!(
            "wall `{}` is tilted; walls turn about Z only",
            b.name
        ));
    }
    Ok(boxes.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_deep_nesting_is_an_error_not_a_stack_overflow() {
        // Found by the urdf fuzzer: 19,780 nested `<a>` inside a `<geometry>` overflowed the
        // 2 MiB stack of the thread reading the file (urdf-rs skips unknown elements
        // recursively).
        let deep = format!(
            "<robot name=\"r\">\n<link name=\"base_link\">\n<collision><geometry>\n{}{}</geometry></collision></link></robot>\n",
            "<a>".repeat(20_000),
            "</a>".repeat(20_000)
        );
        let path = std::env::temp_dir().join(format!("bibo-urdf-deep-{}.urdf", std::process::id()));
        std::fs::write(&path, &deep).unwrap();
        let err = std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn({
                let path = path.clone();
                move || read_parts(&path).unwrap_err()
            })
            .unwrap()
            .join()
            .unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!(
            err.contains("line 4") && err.contains("nested deeper than 64"),
            "{err}"
        );
        // Comments, CDATA, quoted '>' and self-closing tags do not count.
        let fine = format!(
            "<?xml version=\"1.0\"?>\n<!-- {} -->\n<robot name=\"a>b\"><link name=\"l\"><![CDATA[{}]]><box size=\"1 1 1\"/></link></robot>",
            "<a>".repeat(100),
            "<b>".repeat(100)
        );
        assert!(check_depth(&fine).is_ok());
        assert!(check_depth(&"<a/>".repeat(1000)).is_ok());
    }
}
