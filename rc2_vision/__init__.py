"""rc2_vision: visual servoing of 002 §19 and 003 chapter 10.

Pure layer (numpy / OpenCV, no ROS): ``camera_model`` (thin lens, pinhole and its inverse,
intrinsics from a CameraInfo K), ``features`` (coloured blobs, centroids, image moments from rgb8
images), ``interaction`` (interaction matrices and the image Jacobian), ``pose`` (analytic pose
from four coplanar points, iterative estimation with the inverse image Jacobian), ``control``
(IBVS, PBVS, PD + gravity). Nodes in ``rc2_vision.nodes``: ``feature_extractor_node`` and
``visual_servo_node``. See docs/vision.md.
"""
