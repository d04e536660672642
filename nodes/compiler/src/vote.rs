//! Majority vote over the attribute-analysis instances (paper 3.2: five parallel instances).

use std::hash::Hash;

use crate::backend::{Attributes, StageError};

/// The most frequent item; ties go to the one seen first. `None` for no items.
pub fn majority<T: Eq + Hash + Clone>(items: impl IntoIterator<Item = T>) -> Option<T> {
    let mut counts: Vec<(T, usize)> = Vec::new();
    for item in items {
        match counts.iter_mut().find(|(t, _)| *t == item) {
            Some((_, n)) => *n += 1,
            None => counts.push((item, 1)),
        }
    }
    // max_by_key keeps the last maximum; scanning reversed keeps the first seen.
    counts
        .into_iter()
        .rev()
        .max_by_key(|(_, n)| *n)
        .map(|(t, _)| t)
}

/// The voted attributes: each field by majority over the well-formed answers (the caption
/// from an answer that agrees with the voted roles and type). Errs with the first error when
/// no answer is well-formed.
pub fn vote_attributes(
    answers: Vec<Result<Attributes, StageError>>,
) -> Result<Attributes, StageError> {
    let ok: Vec<Attributes> = answers.iter().filter_map(|a| a.clone().ok()).collect();
    if ok.is_empty() {
        return Err(answers
            .into_iter()
            .find_map(Result::err)
            .unwrap_or_else(|| StageError::Backend("no attribute answers".into())));
    }
    let roles = majority(ok.iter().map(|a| a.roles.clone())).expect("non-empty");
    let interaction = majority(ok.iter().map(|a| a.interaction)).expect("non-empty");
    let key_joints = majority(ok.iter().map(|a| {
        let mut j = a.key_joints.clone();
        j.sort();
        j.dedup();
        j
    }))
    .expect("non-empty");
    let use_ik = majority(ok.iter().map(|a| a.use_ik)).expect("non-empty");
    let caption = ok
        .iter()
        .find(|a| a.roles == roles && a.interaction == interaction)
        .map(|a| a.caption.clone())
        .expect("the voted roles and type come from one answer at least");
    Ok(Attributes {
        caption,
        roles,
        interaction,
        key_joints,
        use_ik,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{InteractionKind, KeyJoint, Roles};

    fn answer(target: &str, kind: InteractionKind, joints: &[KeyJoint]) -> Attributes {
        Attributes {
            caption: format!("A person uses the {target}."),
            roles: Roles {
                target: Some(target.into()),
                ..Default::default()
            },
            interaction: kind,
            key_joints: joints.to_vec(),
            use_ik: true,
        }
    }

    #[test]
    fn majority_breaks_ties_by_first_seen() {
        assert_eq!(majority([2, 1, 1, 2, 3]), Some(2));
        assert_eq!(majority([3, 1, 1]), Some(1));
        assert_eq!(majority(Vec::<u8>::new()), None);
    }

    #[test]
    fn three_of_five_win_each_field_and_malformed_ones_do_not_count() {
        use InteractionKind::*;
        use KeyJoint::*;
        let answers = vec![
            Ok(answer("lamp1", Contact, &[RightHand])),
            Ok(answer("table1", Contact, &[LeftHand])),
            Err(StageError::Format("no target line".into())),
            Ok(answer("lamp1", NonContact, &[RightHand])),
            Ok(answer("lamp1", Contact, &[RightHand])),
        ];
        let v = vote_attributes(answers).unwrap();
        assert_eq!(v.roles.target.as_deref(), Some("lamp1"));
        assert_eq!(v.interaction, Contact);
        assert_eq!(v.key_joints, vec![RightHand]);
        assert_eq!(v.caption, "A person uses the lamp1.");
        let e = vote_attributes(vec![Err(StageError::Format("x".into()))]).unwrap_err();
        assert_eq!(e, StageError::Format("x".into()));
    }
}
