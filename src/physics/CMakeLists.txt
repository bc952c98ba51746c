# Sources of the physics area are added here.
