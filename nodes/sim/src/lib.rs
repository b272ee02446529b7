//! Girona 500 simulator: thruster model, Fossen 6-DOF dynamics, worlds and episodes
//! (pure and deterministic given a seed); the `girona_sim` node wires it to topics.
