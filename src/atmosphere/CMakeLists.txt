# Sources of the atmosphere area are added here.
