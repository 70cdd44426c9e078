# The default topic mapping of `kejia import` (docs/replay.md): ROS topic -> KeJia topic.
#
# A value is the KeJia topic, or a mapping with `topic` and, for std_msgs/String dialogue
# topics, `speaker` (user or robot) and optionally `confidence` (the ASR confidence given
# to every line, default 1.0). Message types are taken from the bag: sensor_msgs/Image,
# CompressedImage, CameraInfo, LaserScan, tf2_msgs/TFMessage and std_msgs/String.
# Topics not listed here are listed by the import and skipped.
topics:
  /camera/rgb/image_raw: /kinect/rgb
  /camera/rgb/image_color: /kinect/rgb
  /camera/rgb/image_raw/compressed: /kinect/rgb
  /camera/depth_registered/image_raw: /kinect/depth
  /camera/depth_registered/image_raw/compressedDepth: /kinect/depth
  /camera/depth_registered/image: /kinect/depth
  /camera/rgb/camera_info: /kinect/calibration
  /camera1394/image_raw: /camera1394/image
  /camera1394/image_raw/compressed: /camera1394/image
  /camera1394/camera_info: /camera1394/calibration
  /scan: /laser/scan
  /tf: /tf
  /tf_static: /tf
  /speech/recognized:
    topic: /dialogue
    speaker: user
  /speech/say:
    topic: /dialogue
    speaker: robot
