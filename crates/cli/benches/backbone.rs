//! Backbone benchmarks: CDR encode/decode of a 40-frame motion chunk, and the
//! publish → receive round trip between two nodes over DDS on loopback.
//!
//! `cargo bench -p bibo --bench backbone`; figures go in docs/benchmarks.md.

use bibo_msgs::qos::QosKind;
use bibo_msgs::{cdr, samples, std_msgs, MotionChunk, RosMessage};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

fn cdr_codec(c: &mut Criterion) {
    let chunk = samples::motion_chunk(40);
    let bytes = cdr::encode(&chunk);
    let mut g = c.benchmark_group("cdr");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("encode_motion_chunk_40_frames", |b| {
        b.iter(|| cdr::encode(black_box(&chunk)))
    });
    g.bench_function("decode_motion_chunk_40_frames", |b| {
        b.iter(|| cdr::decode::<MotionChunk>(black_box(&bytes)).unwrap())
    });
    g.finish();
}

/// Starts an echo node on its own thread: everything on `/bench/ping` comes back on `/bench/pong`.
fn spawn_echo<T: RosMessage>(shutdown: Shutdown) {
    std::thread::spawn(move || {
        let mut node = BiboNode::new("bench_echo", &NodeArgs::default(), shutdown.clone()).unwrap();
        let mut ping = node
            .subscription_on::<T>("/bench/ping", QosKind::Reliable)
            .unwrap();
        let pong = node
            .publisher_on::<T>("/bench/pong", QosKind::Reliable)
            .unwrap();
        let mut waits = WaitSet::new().unwrap();
        waits.add(&mut ping).unwrap();
        while !shutdown.requested() {
            waits.wait(Duration::from_millis(50)).unwrap();
            while let Ok(Some((m, _))) = ping.take() {
                pong.publish(m).unwrap();
            }
        }
    });
}

fn round_trip<T: RosMessage>(c: &mut Criterion, name: &str, msg: T) {
    let shutdown = Shutdown::new();
    spawn_echo::<T>(shutdown.clone());
    let mut node = BiboNode::new("bench_client", &NodeArgs::default(), shutdown.clone()).unwrap();
    let ping = node
        .publisher_on::<T>("/bench/ping", QosKind::Reliable)
        .unwrap();
    let mut pong = node
        .subscription_on::<T>("/bench/pong", QosKind::Reliable)
        .unwrap();
    let mut waits = WaitSet::new().unwrap();
    waits.add(&mut pong).unwrap();
    // Warm the path until a message makes it round.
    'warm: for _ in 0..100 {
        ping.publish(msg.clone()).unwrap();
        for _ in 0..10 {
            waits.wait(Duration::from_millis(50)).unwrap();
            if let Ok(Some(_)) = pong.take() {
                break 'warm;
            }
        }
    }
    std::thread::sleep(Duration::from_millis(500));
    while let Ok(Some(_)) = pong.take() {}
    c.bench_function(name, |b| {
        b.iter(|| {
            ping.publish(msg.clone()).unwrap();
            loop {
                if let Ok(Some(m)) = pong.take() {
                    break black_box(m);
                }
                waits.wait(Duration::from_millis(100)).unwrap();
            }
        })
    });
    shutdown.request();
}

fn dds_round_trip(c: &mut Criterion) {
    // A domain of its own, on loopback (the runtime's default).
    std::env::set_var("ROS_DOMAIN_ID", "151");
    round_trip(
        c,
        "dds_round_trip/std_msgs_string",
        std_msgs::String {
            data: "have a rest".into(),
        },
    );
    round_trip(
        c,
        "dds_round_trip/motion_chunk_40_frames",
        samples::motion_chunk(40),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(5)).sample_size(50);
    targets = cdr_codec, dds_round_trip
}
criterion_main!(benches);
