//! The VLM backend (paper 3.2, C.2): each stage's conversation is built from the prompts in
//! `prompts/`, carries the rendered images the stage needs, is sent to an OpenAI-compatible
//! server through [`bibo_vlm::VlmClient`], and its answer is read strictly; the attribute
//! stage asks its instances as concurrent requests. Every exchange is kept for the saved
//! planning steps; the API key never enters a conversation.

pub mod answers;
pub mod describe;
pub mod images;

use crate::backend::{
    AttributeQuery, Attributes, Backend, DirectionQuery, DistanceQuery, Exchange, FacingQuery,
    InteractionKind, JointAnswer, JointMode, JointQuery, NamedImage, PlanAnswer, PlanQuery,
    PoseQuery, RefineAnswer, RefineQuery, ReflectionNote, Stage, StageContext, StageError,
    StandPoseAnswer,
};
use answers::Spot;
use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel};
use bibo_vlm::answer::{marker, sentences, FormatError};
use bibo_vlm::prompts::Stage as Prompt;
use bibo_vlm::{ApiKey, Conversation, Message, PngImage, Prompts, Role, VlmClient, VlmConfig};
use std::path::{Path, PathBuf};

/// The base-URL checks of the VLM client, for callers that show or pass on a URL
/// (`bibo run --vlm-url`): credentials are refused and redacted as `***`.
pub use bibo_vlm::{check_base_url, redact_url};

/// The compiler node's VLM parameters: a `vlm` section (as `config/vlm.yaml` gives when passed
/// as a params file) or a `vlm_config` file, and `vlm_url` / `vlm_model` overrides
/// (`-p vlm_url:=http://127.0.0.1:11434/v1`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VlmParams {
    /// The inline `vlm` section.
    pub section: Option<serde_yaml::Value>,
    /// A VLM config file; empty: none.
    pub config_file: PathBuf,
    /// Base URL override; empty: keep.
    pub url: String,
    /// Model override; empty: keep.
    pub model: String,
}

impl VlmParams {
    /// Removes the VLM parameters from the node's parameter map.
    pub fn take(map: &mut serde_yaml::Mapping) -> Result<Self, String> {
        let text = |map: &mut serde_yaml::Mapping, key: &str| match map.remove(key) {
            None | Some(serde_yaml::Value::Null) => Ok(String::new()),
            Some(serde_yaml::Value::String(s)) => Ok(s),
            Some(other) => Err(format!("parameter {key}: expected a string, got {other:?}")),
        };
        Ok(Self {
            section: map.remove("vlm"),
            config_file: PathBuf::from(text(map, "vlm_config")?),
            url: text(map, "vlm_url")?,
            model: text(map, "vlm_model")?,
        })
    }

    /// The endpoint settings: the section, else the file, else the defaults; then the overrides.
    pub fn config(&self) -> Result<VlmConfig, String> {
        let mut config = match (&self.section, self.config_file.as_os_str().is_empty()) {
            (Some(section), _) => {
                let text = serde_yaml::to_string(section).map_err(|e| e.to_string())?;
                VlmConfig::from_yaml(&text, "parameter vlm").map_err(|e| e.to_string())?
            }
            (None, false) => VlmConfig::from_file(&self.config_file).map_err(|e| e.to_string())?,
            (None, true) => VlmConfig::default(),
        };
        if !self.url.is_empty() {
            config.base_url = self.url.clone();
        }
        if !self.model.is_empty() {
            config.model = self.model.clone();
        }
        config.validate().map_err(|e| format!("VLM config: {e}"))?;
        Ok(config)
    }
}

/// The planning budget (`planning_budget_s`) a VLM config file gives.
pub fn config_file_budget(file: &Path) -> anyhow::Result<f64> {
    Ok(VlmConfig::from_file(file)?.planning_budget_s)
}

/// The default planning budget, seconds.
pub fn default_budget_s() -> f64 {
    VlmConfig::default().planning_budget_s
}

/// Distance labels drawn by the renderer match a planner label when this close, m.
const DISTANCE_MATCH_M: f32 = 0.05;

/// A [`Backend`] that asks a VLM.
pub struct VlmBackend {
    client: VlmClient,
    prompts: Prompts,
    exchanges: Vec<Exchange>,
    /// Next-action rounds of the current instruction: the status sent and the answer got,
    /// matched against the query's history (rolled-back answers drop out).
    rounds: Vec<(String, PlanAnswer)>,
    rounds_for: Vec<String>,
}

impl VlmBackend {
    /// A backend asking through `client` with `prompts`.
    pub fn new(client: VlmClient, prompts: Prompts) -> Self {
        Self {
            client,
            prompts,
            exchanges: Vec::new(),
            rounds: Vec::new(),
            rounds_for: Vec::new(),
        }
    }

    /// A backend for the endpoint `config` names: the API key from the environment variable
    /// it names, prompts from `prompts_dir` (else the shipped ones).
    pub fn from_config(config: VlmConfig) -> Result<Self, String> {
        if !config.api_key_env.is_empty() && ApiKey::from_env(&config.api_key_env).is_none() {
            tracing::warn!(var = %config.api_key_env, "VLM API key variable is unset or empty; sending no key");
        }
        let prompts = if config.prompts_dir.is_empty() {
            Prompts::shipped()
        } else {
            Prompts::load_dir(Path::new(&config.prompts_dir)).map_err(|e| e.to_string())?
        };
        let client = VlmClient::from_env(config).map_err(|e| e.to_string())?;
        Ok(Self::new(client, prompts))
    }

    /// A backend for the compiler node's VLM parameters.
    pub fn from_params(params: &VlmParams) -> Result<Self, String> {
        Self::from_config(params.config()?)
    }

    /// The client in use.
    pub fn client(&self) -> &VlmClient {
        &self.client
    }

    /// The backend with `hook` told of every VLM attempt that failed and is retried.
    pub fn with_retry_hook(mut self, hook: bibo_vlm::RetryHook) -> Self {
        self.client.set_retry_hook(hook);
        self
    }

    fn render(
        &self,
        prompt: Prompt,
        values: &[(&str, &str)],
        images: &[PngImage],
    ) -> Result<Vec<Message>, StageError> {
        self.prompts
            .get(prompt)
            .render(values, images)
            .map_err(|e| StageError::Backend(e.to_string()))
    }

    /// The reflection message explaining `note` (paper C.2, rule-based reflection).
    fn reflection(&self, note: &ReflectionNote) -> Result<Vec<Message>, StageError> {
        let fixes = if note.fixes.is_empty() {
            vec!["try another action".to_string()]
        } else {
            note.fixes.clone()
        };
        let solutions: Vec<String> = fixes.iter().map(|f| format!("- {f}")).collect();
        self.render(
            Prompt::Reflection,
            &[
                ("reason", &note.reason),
                ("solutions", &solutions.join("\n")),
            ],
            &[],
        )
    }

    /// A single-turn stage's conversation: its prompt, then the reflection notes this stage
    /// got earlier for the same action.
    fn single_turn(
        &self,
        stage: Stage,
        prompt: Prompt,
        (ctx, action): (&StageContext, &str),
        values: &[(&str, &str)],
        images: &[PngImage],
    ) -> Result<Conversation, StageError> {
        let mut messages = self.render(prompt, values, images)?;
        for note in ctx
            .notes
            .iter()
            .filter(|n| n.stage == stage && n.action == action)
        {
            messages.extend(self.reflection(note)?);
        }
        Ok(Conversation { messages })
    }

    /// Sends conversations concurrently (one request each) and keeps the exchanges.
    fn ask(
        &mut self,
        stage: Stage,
        conversations: &[Conversation],
    ) -> Vec<Result<String, StageError>> {
        let results = self.client.complete_many(conversations);
        let key = self.client.key().cloned();
        let scrub = |t: &str| bibo_vlm::secret::scrub(key.as_ref(), t);
        conversations
            .iter()
            .zip(results)
            .map(|(conversation, result)| {
                let (answer, out) = match result {
                    Ok(c) => (c.text.clone(), Ok(c.text)),
                    Err(e) => {
                        let reason = scrub(&e.to_string());
                        (
                            format!("(no answer: {reason})"),
                            Err(StageError::Backend(reason)),
                        )
                    }
                };
                let images = conversation
                    .messages
                    .iter()
                    .flat_map(Message::images)
                    .map(|i| NamedImage {
                        name: format!("{}.png", i.name),
                        png: i.bytes.clone(),
                    })
                    .collect();
                let prompt = scrub(&conversation.transcript(|i| format!("{}.png", i.name)));
                self.exchanges.push(Exchange {
                    stage,
                    prompt,
                    answer: scrub(&answer),
                    images,
                });
                out
            })
            .collect()
    }

    fn ask_one(&mut self, stage: Stage, conversation: Conversation) -> Result<String, StageError> {
        self.ask(stage, &[conversation])
            .pop()
            .expect("one answer per conversation")
    }

    /// The next-action rounds matching `history`, in order (status text, answer).
    fn matched_rounds(&self, history: &[PlanAnswer]) -> Vec<(String, PlanAnswer)> {
        let mut cursor = 0;
        history
            .iter()
            .map(
                |h| match self.rounds[cursor..].iter().position(|(_, a)| a == h) {
                    Some(i) => {
                        cursor += i + 1;
                        self.rounds[cursor - 1].clone()
                    }
                    None => ("(status not recorded)".to_string(), h.clone()),
                },
            )
            .collect()
    }
}

fn format(e: FormatError) -> StageError {
    StageError::Format(e.0)
}

/// The command text of a next-action answer, as the model is asked to write it.
fn command_text(answer: &PlanAnswer) -> String {
    match answer {
        PlanAnswer::Skip => "skip()".into(),
        PlanAnswer::Start(a) => format!("start(\"{a}\")"),
        PlanAnswer::Stop(a) => format!("stop(\"{a}\")"),
    }
}

impl Backend for VlmBackend {
    fn name(&self) -> &str {
        "vlm"
    }

    fn begin_step(&mut self) {
        self.client.start_budget();
    }

    fn refine(&mut self, query: &RefineQuery) -> Result<RefineAnswer, StageError> {
        let ctx = &query.ctx;
        let views = images::scene_views(&ctx.scene)?;
        let objects = describe::objects(&ctx.scene);
        let values = [
            ("instruction", ctx.instruction.as_str()),
            ("objects", objects.as_str()),
        ];
        let conversation =
            self.single_turn(Stage::Refine, Prompt::Refine, (ctx, ""), &values, &views)?;
        let text = self.ask_one(Stage::Refine, conversation)?;
        let instructions = sentences(&text)
            .map_err(format)?
            .into_iter()
            .map(|s| format!("{s}."))
            .collect();
        Ok(RefineAnswer { instructions })
    }

    fn next_action(&mut self, query: &PlanQuery) -> Result<PlanAnswer, StageError> {
        let ctx = &query.ctx;
        if self.rounds_for != query.refined {
            self.rounds.clear();
            self.rounds_for = query.refined.clone();
        }
        let views = images::scene_views(&ctx.scene)?;
        let objects = describe::objects(&ctx.scene);
        let instructions = describe::numbered(&query.refined);
        let values = [
            ("objects", objects.as_str()),
            ("instruction", instructions.as_str()),
        ];
        let mut messages = self.render(Prompt::NextAction, &values, &views)?;
        let turn = |backend: &Self, status: &str| -> Result<Vec<Message>, StageError> {
            backend.render(Prompt::NextActionTurn, &[("status", status)], &[])
        };
        for (status, answer) in self.matched_rounds(&query.history) {
            messages.extend(turn(self, &status)?);
            messages.push(Message::text(Role::Assistant, command_text(&answer)));
        }
        // Rejected starts stay in the conversation with the reason (paper C.2 box "Explicit
        // Insertion of Reflection Results").
        for note in &ctx.notes {
            messages.push(Message::text(
                Role::Assistant,
                command_text(&PlanAnswer::Start(note.action.clone())),
            ));
            messages.extend(self.reflection(note)?);
        }
        let status = format!(
            "Position: {}\nState: {}\nHolding: {}",
            describe::position(&ctx.agent),
            describe::actions(&query.finished, &ctx.agent),
            describe::holding(&ctx.agent)
        );
        messages.extend(turn(self, &status)?);
        let text = self.ask_one(Stage::NextAction, Conversation { messages })?;
        let answer = answers::plan_answer(&text).map_err(format)?;
        self.rounds.push((status, answer.clone()));
        Ok(answer)
    }

    fn attributes(&mut self, query: &AttributeQuery) -> Vec<Result<Attributes, StageError>> {
        let ctx = &query.ctx;
        let (marked, named) = describe::mark_objects(&query.action, &ctx.scene);
        let state = describe::state(&ctx.agent);
        let mut conversations = Vec::new();
        for k in 1..=query.instances {
            let instance = format!("VLM-{k}");
            let roles = [
                ("instance", instance.as_str()),
                ("caption", marked.as_str()),
            ];
            let details = [
                ("instance", instance.as_str()),
                ("caption", marked.as_str()),
                ("state", state.as_str()),
            ];
            let pair = self
                .single_turn(
                    Stage::Attributes,
                    Prompt::Roles,
                    (ctx, &query.action),
                    &roles,
                    &[],
                )
                .and_then(|r| {
                    Ok((
                        r,
                        self.single_turn(
                            Stage::Attributes,
                            Prompt::Details,
                            (ctx, &query.action),
                            &details,
                            &[],
                        )?,
                    ))
                });
            match pair {
                Ok((r, d)) => {
                    conversations.push(r);
                    conversations.push(d);
                }
                Err(e) => return vec![Err(e); query.instances],
            }
        }
        let texts = self.ask(Stage::Attributes, &conversations);
        let names: Vec<&str> = named.iter().map(String::as_str).collect();
        texts
            .chunks(2)
            .map(|pair| {
                let roles = answers::roles(pair[0].as_ref().map_err(Clone::clone)?, &names)
                    .map_err(format)?;
                let details =
                    answers::details(pair[1].as_ref().map_err(Clone::clone)?).map_err(format)?;
                Ok(Attributes {
                    caption: details.caption,
                    roles,
                    interaction: details.interaction,
                    key_joints: details.key_joints,
                    use_ik: details.use_ik,
                })
            })
            .collect()
    }

    fn direction(&mut self, query: &DirectionQuery) -> Result<DirectionLabel, StageError> {
        let pose = &query.pose;
        let ctx = &pose.ctx;
        let anchor = images::object(&ctx.scene, &pose.anchor)?;
        let views = images::anchor_images(&ctx.scene, anchor)?;
        let labels = describe::direction_labels(&query.available, &pose.anchor);
        let values = [
            ("anchor", pose.anchor.as_str()),
            ("marker_meaning", describe::marker_meaning(pose.interaction)),
            ("labels", labels.as_str()),
            ("caption", pose.caption.as_str()),
        ];
        let conversation = self.single_turn(
            Stage::Direction,
            Prompt::Direction,
            (ctx, &pose.action),
            &values,
            &views,
        )?;
        let text = self.ask_one(Stage::Direction, conversation)?;
        let valid: Vec<u32> = query
            .available
            .iter()
            .map(|l| u32::from(l.number()))
            .collect();
        let n = marker(&text, &valid).map_err(format)?;
        Ok(DirectionLabel::new(n as u8).expect("one of the available labels"))
    }

    fn distance(&mut self, query: &DistanceQuery) -> Result<DistanceLabel, StageError> {
        let ctx = &query.ctx;
        let anchor = images::object(&ctx.scene, &query.anchor)?;
        let target = images::object(&ctx.scene, query.target.as_deref().unwrap_or(&query.anchor))?;
        let (map, drawn) = images::distance_map(&ctx.scene, anchor, target, query.direction)?;
        // The renderer numbers the points it could draw; keep those that are planner labels.
        let shown: Vec<(u32, DistanceLabel, f32)> = drawn
            .iter()
            .filter_map(|&(n, d)| {
                let label = query
                    .available
                    .iter()
                    .find(|l| (l.gap() - d).abs() < DISTANCE_MATCH_M)?;
                Some((n, *label, d))
            })
            .collect();
        if shown.is_empty() {
            return Err(StageError::Backend(format!(
                "no stand point along direction {} of {} is free",
                query.direction, query.anchor
            )));
        }
        let labels = describe::distance_labels(
            &shown.iter().map(|s| (s.0, s.2)).collect::<Vec<_>>(),
            &query.anchor,
        );
        let objects = describe::objects(&ctx.scene);
        let values = [
            ("target", target.name.as_str()),
            ("objects", objects.as_str()),
            ("labels", labels.as_str()),
            ("caption", query.caption.as_str()),
        ];
        let conversation = self.single_turn(
            Stage::Distance,
            Prompt::Distance,
            (ctx, &query.action),
            &values,
            &[map],
        )?;
        let text = self.ask_one(Stage::Distance, conversation)?;
        let valid: Vec<u32> = shown.iter().map(|s| s.0).collect();
        let n = marker(&text, &valid).map_err(format)?;
        Ok(shown.iter().find(|s| s.0 == n).expect("a shown label").1)
    }

    fn facing(&mut self, query: &FacingQuery) -> Result<FacingLabel, StageError> {
        let ctx = &query.ctx;
        // Arrow 1 points at the target when the action has one, else at the anchor.
        let faced = images::object(&ctx.scene, query.target.as_deref().unwrap_or(&query.anchor))?;
        // Non-distal actions face their anchor up close: the map adds nothing (paper C.2).
        let map = match query.interaction {
            InteractionKind::Distal => vec![images::facing_map(&ctx.scene, faced, query.stand)?],
            _ => Vec::new(),
        };
        let labels = describe::facing_labels(&faced.name);
        let objects = describe::objects(&ctx.scene);
        let values = [
            ("target", faced.name.as_str()),
            ("objects", objects.as_str()),
            ("labels", labels.as_str()),
            ("caption", query.caption.as_str()),
        ];
        let conversation = self.single_turn(
            Stage::Facing,
            Prompt::Facing,
            (ctx, &query.action),
            &values,
            &map,
        )?;
        let text = self.ask_one(Stage::Facing, conversation)?;
        let valid: Vec<u32> = FacingLabel::all().map(|l| u32::from(l.number())).collect();
        let n = marker(&text, &valid).map_err(format)?;
        Ok(FacingLabel::new(n as u8).expect("one of the arrows"))
    }

    fn stand_pose(&mut self, query: &PoseQuery) -> Result<StandPoseAnswer, StageError> {
        let ctx = &query.ctx;
        let anchor = images::object(&ctx.scene, &query.anchor)?;
        let faced = images::object(&ctx.scene, query.target.as_deref().unwrap_or(&query.anchor))?;
        let (image, map) = images::plain_map(&ctx.scene, anchor, faced)?;
        let size = map.image.dimensions();
        let (width, height) = (size.0.to_string(), size.1.to_string());
        let objects = describe::objects(&ctx.scene);
        let values = [
            ("anchor", anchor.name.as_str()),
            ("target", faced.name.as_str()),
            ("objects", objects.as_str()),
            ("where", describe::stand_where(query.interaction)),
            ("width", width.as_str()),
            ("height", height.as_str()),
            ("caption", query.caption.as_str()),
        ];
        let conversation = self.single_turn(
            Stage::StandPose,
            Prompt::StandPose,
            (ctx, &query.action),
            &values,
            &[image],
        )?;
        let text = self.ask_one(Stage::StandPose, conversation)?;
        let answer = answers::stand_pixel(&text, size).map_err(format)?;
        let [x, y] = map.to_world(answer.pixel[0], answer.pixel[1]);
        // The map's x is the world's +X and its up the world's +Y: angles carry over.
        Ok(StandPoseAnswer {
            stand: [x as f32, y as f32],
            yaw: answer.facing as f32,
        })
    }

    fn key_joint(&mut self, query: &JointQuery) -> Result<JointAnswer, StageError> {
        let ctx = &query.ctx;
        let object = images::object(&ctx.scene, &query.object)?;
        let (image, view) = images::grid_image(&ctx.scene, object, query.stand, query.grid)?;
        let side = images::side_of(object, query.stand).side();
        let size = view.image.dimensions();
        let (width, height) = (size.0.to_string(), size.1.to_string());
        let mut values = vec![
            ("view", side),
            ("target", query.object.as_str()),
            ("caption", query.caption.as_str()),
            ("joint", query.joint.name()),
        ];
        if !query.grid {
            values.extend([("width", width.as_str()), ("height", height.as_str())]);
        }
        let (prompt, form) = match (query.mode, query.grid) {
            (JointMode::Full, true) => (Prompt::JointTarget, None),
            (JointMode::Surface, true) => (Prompt::ContactPoint, None),
            (JointMode::Full, false) => (Prompt::JointTargetPixel, Some(size)),
            (JointMode::Surface, false) => (Prompt::ContactPointPixel, Some(size)),
        };
        let conversation = self.single_turn(
            Stage::KeyJoint,
            prompt,
            (ctx, &query.action),
            &values,
            &[image],
        )?;
        let text = self.ask_one(Stage::KeyJoint, conversation)?;
        let (point, spot, direction, distance, exert_force) = match query.mode {
            JointMode::Full => {
                let t = answers::full_target(&text, form).map_err(format)?;
                (t.point, t.spot, Some(t.direction), Some(t.distance), false)
            }
            JointMode::Surface => {
                let t = answers::surface_target(&text, form).map_err(format)?;
                (t.point, t.spot, None, None, t.force)
            }
        };
        let (cell, surface) = match spot {
            Spot::Cell(cell) => (Some(cell), view.cell_point(u32::from(cell.number()))),
            Spot::Pixel([x, y]) => (None, images::pixel_point(&view, x, y)),
        };
        let surface = surface.ok_or_else(|| {
            StageError::Format(format!(
                "{spot} is not on the {} in the picture",
                query.object
            ))
        })?;
        Ok(JointAnswer {
            target_point: point,
            cell,
            direction,
            distance,
            exert_force,
            surface_point: Some([surface[0] as f32, surface[1] as f32, surface[2] as f32]),
        })
    }

    fn take_exchanges(&mut self) -> Vec<Exchange> {
        std::mem::take(&mut self.exchanges)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(yaml: &str) -> Result<VlmParams, String> {
        VlmParams::take(&mut serde_yaml::from_str(yaml).unwrap())
    }

    #[test]
    fn node_parameters_pick_the_section_file_and_overrides() {
        let p =
            params("vlm: {model: m1, max_retries: 3}\nvlm_url: http://127.0.0.1:9/v1\n").unwrap();
        let c = p.config().unwrap();
        assert_eq!(
            (c.model.as_str(), c.max_retries, c.base_url.as_str()),
            ("m1", 3, "http://127.0.0.1:9/v1")
        );
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/vlm.yaml");
        let p = params(&format!(
            "vlm_config: {}\nvlm_model: qwen2.5-vl\n",
            shipped.display()
        ))
        .unwrap();
        assert_eq!(p.config().unwrap().model, "qwen2.5-vl");
        assert_eq!(params("").unwrap().config().unwrap(), VlmConfig::default());
        assert!(params("vlm: {modle: x}")
            .unwrap()
            .config()
            .unwrap_err()
            .contains("modle"));
        assert!(params("vlm_url: ftp://x")
            .unwrap()
            .config()
            .unwrap_err()
            .contains("base_url"));
        assert!(params("vlm_url: 3").is_err());
    }
}
