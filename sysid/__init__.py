"""System identification tools that talk to a plant, never to MuJoCo."""
