# The KeJia robot (docs/recording.md): what `kejia record --robot robots/kejia.yaml` records.
#
# Every device is a source of the registry (`kejia sources` lists them and their options);
# its key is its name. Rates are the expected rates in Hz (the live status compares them,
# a topic silent for 10 periods, at least faults.stall_s, gets a gap event).
robot: kejia
description: KeJia on its table-top set-up - Kinect and tf through ROS 2 (rmw_zenoh), Hokuyo UTM-30LX over SCIP 2.0, 1394 camera through OpenCV, ASR and speech output on a local socket

recording:            # the codecs and chunks of `kejia record` (its options override these)
  rgb: jpeg           # raw | jpeg (quality below)
  jpeg_quality: 90
  depth: raw          # raw | png, both lossless
  compression: zstd   # none | lz4 | zstd
  chunk_duration_s: 1.0

clock:                # recorder.live.clocks.ClockSync, one per device
  window_s: 30        # seconds of device time in the estimate
  warmup_s: 5         # after this much (from the start or a clock jump) the estimate is "warm"

faults:
  stall_s: 2.0        # a device silent this long is reconnected; the least gap of a topic
  stall_periods: 10   # a topic silent for this many expected periods has a gap
  backoff_s: 0.1      # first wait before reconnecting, doubled per failure ...
  backoff_max_s: 5.0  # ... up to this

devices:
  ros:                          # the Kinect driver and tf on the robot's ROS 2 computer
    type: zenoh
    mode: client
    connect: [tcp/127.0.0.1:7447]   # the rmw_zenoh router (zenohd); scouting stays off
    domain: 0
    stall_s: 2.0
    frames:                     # the driver's frame names -> the KeJia frames
      camera_rgb_optical_frame: kinect_rgb
      camera_depth_optical_frame: kinect_rgb
      base_laser_link: laser
    topics:
      /camera/rgb/image_raw: {topic: /kinect/rgb, rate_hz: 30}
      /camera/depth_registered/image_raw: {topic: /kinect/depth, rate_hz: 30}
      /camera/rgb/camera_info: {topic: /kinect/calibration, rate_hz: 1}
      /camera1394/camera_info: {topic: /camera1394/calibration, rate_hz: 1}
      /tf: {topic: /tf, rate_hz: 10}
      /tf_static: {topic: /tf}
      # dialogue over ROS 2 instead of the socket below (std_msgs/String, one topic
      # per speaker; remove the dialogue device then):
      # /speech/recognized: {topic: /dialogue, speaker: user, confidence: 1.0}
      # /speech/say: {topic: /dialogue, speaker: robot}
  laser:                        # Hokuyo UTM-30LX, 270 deg, 1081 beams, 40 Hz
    type: scip
    host: 192.168.0.10
    port: 10940
    frame_id: laser
    rate_hz: 40
  camera1394:                   # the 1394 high-resolution camera, 1280x960
    type: camera
    device: "0"
    backend: firewire
    topic: /camera1394/image
    frame_id: camera1394
    rate_hz: 15
    width: 1280
    height: 960
  dialogue:                     # the ASR (user turns with confidence) and speech output
    type: dialogue
    host: 127.0.0.1
    port: 7450
