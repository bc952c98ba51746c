# Sources of the flight area are added here.
