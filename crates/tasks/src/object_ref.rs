//! Target names `category[index][*]`: a category, an optional instance index, and an optional
//! `*` that keeps the matched object available to later wildcard matches.

use bibo_core::scene::{Scene, SceneObject};
use std::fmt;

/// A parsed target name.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ObjectRef {
    /// The category, e.g. `sofa`, `book stack`.
    pub category: String,
    /// The instance index, if one object is meant (`sofa1`).
    pub index: Option<u32>,
    /// Whether the matched object stays available for later wildcard matches (`*`).
    pub keep: bool,
}

impl ObjectRef {
    /// Parses `category[index][*]`; errors say what is missing.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let (t, keep) = match t.strip_suffix('*') {
            Some(rest) => (rest, true),
            None => (t, false),
        };
        let digits = t.len() - t.trim_end_matches(|c: char| c.is_ascii_digit()).len();
        let (category, index) = t.split_at(t.len() - digits);
        let category = category.trim_end();
        if category.is_empty() {
            return Err(format!("`{text}` has no category"));
        }
        if category.contains('*') {
            return Err(format!("`{text}`: `*` may only end the name"));
        }
        let index = if index.is_empty() {
            None
        } else {
            Some(
                index
                    .parse()
                    .map_err(|_| format!("`{text}`: index {index} is too large"))?,
            )
        };
        Ok(Self {
            category: category.to_string(),
            index,
            keep,
        })
    }

    /// Whether `object` is an instance this reference may mean (ignoring visits).
    pub fn names(&self, object: &SceneObject) -> bool {
        object.category == self.category
            && match self.index {
                Some(i) => object.name == format!("{}{}", self.category, i),
                None => true,
            }
    }

    /// Whether any object of the scene has this name, visited or not.
    pub fn names_any(&self, scene: &Scene) -> bool {
        scene.objects.iter().any(|o| self.names(o))
    }

    /// The scene objects this reference may match, given the objects already visited: an
    /// indexed reference always means its object; a bare category means any unvisited one.
    pub fn candidates<'s>(&self, scene: &'s Scene, visited: &[u32]) -> Vec<&'s SceneObject> {
        scene
            .objects
            .iter()
            .filter(|o| self.names(o) && (self.index.is_some() || !visited.contains(&o.id)))
            .collect()
    }
}

impl fmt::Display for ObjectRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.category)?;
        if let Some(i) = self.index {
            write!(f, "{i}")?;
        }
        if self.keep {
            write!(f, "*")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_form() {
        let r = ObjectRef::parse("book stack2*").unwrap();
        assert_eq!(
            (r.category.as_str(), r.index, r.keep),
            ("book stack", Some(2), true)
        );
        let r = ObjectRef::parse("sofa").unwrap();
        assert_eq!(
            (r.category.as_str(), r.index, r.keep),
            ("sofa", None, false)
        );
        let r = ObjectRef::parse("tv1").unwrap();
        assert_eq!(
            (r.category.as_str(), r.index, r.keep),
            ("tv", Some(1), false)
        );
        assert_eq!(ObjectRef::parse("cup*").unwrap().to_string(), "cup*");
        assert!(ObjectRef::parse("12").is_err());
        assert!(ObjectRef::parse("*").is_err());
        assert!(ObjectRef::parse("so*fa").is_err());
    }
}
