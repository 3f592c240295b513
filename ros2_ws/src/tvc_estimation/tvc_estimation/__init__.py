"""Attitude estimation of the TVC platform: the thesis's complementary filter on rotation matrices, a bias-tracking filter, encoder attitude."""
