//! The `navigator` service node over real DDS (loopback, a domain of its own): a client asks
//! `/plan_path` and gets the same waypoints the library plans, or the library's error.

use std::time::{Duration, Instant};

use bibo_msgs::geometry_msgs::{Point, Vector3};
use bibo_msgs::plan_path::{self, Request, Response};
use bibo_msgs::qos::QosKind;
use bibo_msgs::topics;
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use bibo_scene::{generate_scenes, GenOptions, WalkMap};
use ros2_client::{Client, Name, ServiceMapping};

/// This file's DDS domain (the state machine's tests use 100 and up).
const DOMAIN: &str = "101";

/// Sends `request` until a response arrives (requests sent before the service is matched
/// are lost), or panics after `timeout`.
fn call(client: &Client<Request, Response>, request: &Request, timeout: Duration) -> Response {
    let start = Instant::now();
    while start.elapsed() < timeout {
        let id = client
            .send_request(request.clone())
            .expect("sending the request");
        let sent = Instant::now();
        while sent.elapsed() < Duration::from_secs(1) {
            if let Some((rid, response)) = client.receive_response().expect("reading the response")
            {
                if rid == id {
                    return response;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    panic!(
        "no answer from {} within {timeout:?}",
        topics::PLAN_PATH_SERVICE
    );
}

#[test]
fn plan_path_service_answers_with_the_library_path_and_errors() {
    // SAFETY of intent: this test binary holds one test, so no other thread reads the env.
    std::env::set_var("ROS_DOMAIN_ID", DOMAIN);
    std::env::remove_var("BIBO_DDS_NETWORKS");
    let out = std::env::temp_dir().join(format!("bibo_navigator_service_{}", std::process::id()));
    let scenes = generate_scenes(
        &GenOptions {
            count: 1,
            seed: 7,
            living_room_share: 1.0,
        },
        &out,
    )
    .unwrap();
    let scene = bibo_scene::load_scene(&scenes[0].dir).unwrap();
    let walk = WalkMap::new(&scene, 0.3).expect("walkable floor");
    let (start, goal) = (walk.sample(1).unwrap(), walk.sample(2).unwrap());
    let expected = Navigator::new(&scene, &NavigatorParams::default())
        .unwrap()
        .plan(start, goal, None)
        .unwrap();

    let shutdown = Shutdown::new();
    let scene_dir = scenes[0].dir.display().to_string();
    let args = NodeArgs::parse([
        "--ros-args".to_string(),
        "-p".into(),
        format!("scene_dir:={scene_dir}"),
    ])
    .unwrap();
    let server_shutdown = shutdown.clone();
    let server = std::thread::spawn(move || {
        let node = BiboNode::new("navigator", &args, server_shutdown).unwrap();
        bibo_state_machine::service::run_navigator(node)
    });

    let mut node = BiboNode::new("plan_client", &NodeArgs::default(), shutdown.clone()).unwrap();
    let qos = QosKind::Reliable.profile();
    let client = node
        .ros_node()
        .create_client::<Request, Response>(
            ServiceMapping::Enhanced,
            &Name::parse(topics::PLAN_PATH_SERVICE).unwrap(),
            &plan_path::service_type_name(),
            qos.clone(),
            qos,
        )
        .unwrap();

    let point = |p: [f32; 2]| Point::from_f32([p[0], p[1], 0.0]);
    let request = Request {
        start: point(start),
        goal: point(goal),
        ..Default::default()
    };
    let response = call(&client, &request, Duration::from_secs(30));
    assert!(response.success, "{}", response.error);
    let got: Vec<[f32; 2]> = response
        .waypoints
        .iter()
        .map(|p| [p.x as f32, p.y as f32])
        .collect();
    assert_eq!(got, expected.waypoints);

    // Outside the floor: no path, the library's reason.
    let outside = Request {
        goal: point([1e3, 1e3]),
        has_stand_direction: true,
        stand_direction: Vector3::from_f32([1.0, 0.0, 0.0]),
        ..request
    };
    let response = call(&client, &outside, Duration::from_secs(10));
    assert!(!response.success);
    assert!(response.waypoints.is_empty());
    assert!(response.error.contains("outside"), "{}", response.error);

    shutdown.request();
    server.join().unwrap().unwrap();
    std::fs::remove_dir_all(&out).ok();
}
