# Sources of the ensemble area are added here.
