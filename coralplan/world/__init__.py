"""The tank's world, shared by the data, sim and hardware stages: the coral asset library,
water optics and the camera projection of registered geometry."""
