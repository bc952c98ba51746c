# Sources of the io area are added here.
