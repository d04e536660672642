//! The `sim_bridge` node as a binary of its own (`bibo node sim_bridge` runs the same).

fn main() {
    bibo_runtime::node::main("sim_bridge", bibo_sim::node::run)
}
