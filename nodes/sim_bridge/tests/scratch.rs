use bibo_sim::poses::standing_frame;
use bibo_sim::testing::empty_room;
use bibo_sim::{SimConfig, World};

#[test]
fn scratch_stand() {
    let scene = empty_room(6.0, 6.0);
    let mut world = World::from_scene(&scene, &SimConfig::default()).unwrap();
    let f = standing_frame([0.0, 0.0], 0.0);
    for i in 0..200 {
        let fb = world.step_frame(&f).unwrap();
        if i % 20 == 0 {
            let fz: f32 = fb.contacts.iter().filter(|c| c.object == "floor").map(|c| c.force[2]).sum();
            println!("{:?}", fb.contacts.iter().map(|c| (c.part, c.object.clone(), c.force)).collect::<Vec<_>>());
            println!("{i} pelvis {:.3} tilt {:.3} fallen {} floorFz {:.1} head {:?} lw {:?}", fb.pelvis_height, fb.torso_tilt, fb.fallen, fz, fb.joints[15], fb.joints[20]);
        }
    }
}
