<?xml version="1.0" encoding="UTF-8" standalone="yes"?>
<!-- A ShakeAlert event_message written for the tests from the message
     schema's elements (core_info, gm_info/gmcontour_pred/contour with MMI,
     PGA, PGV and polygon); the event and its numbers are made up. -->
<event_message alg_vers="3.1.4-2018-11-08" category="live" instance="eqinfo2gm-contour@eew-bk-dev1" message_type="update" orig_sys="dm" ref_id="0" ref_src="" timestamp="2019-07-06T03:19:58.250Z" version="3">
  <core_info id="1234">
    <mag units="Mw">6.9</mag>
    <mag_uncer units="Mw">0.3</mag_uncer>
    <lat units="deg">35.7700</lat>
    <lat_uncer units="deg">0.05</lat_uncer>
    <lon units="deg">-117.6000</lon>
    <lon_uncer units="deg">0.05</lon_uncer>
    <depth units="km">8.0</depth>
    <depth_uncer units="km">5.0</depth_uncer>
    <orig_time units="UTC">2019-07-06T03:19:53.040Z</orig_time>
    <orig_time_uncer units="sec">1.0</orig_time_uncer>
    <likelihood>0.9</likelihood>
    <num_stations>12</num_stations>
  </core_info>
  <gm_info>
    <gmcontour_pred number="3">
      <contour>
        <MMI units="">5</MMI>
        <PGA units="cm/s/s">45.0</PGA>
        <PGV units="cm/s">4.2</PGV>
        <polygon number="5">37.2,-117.6 35.77,-115.8 34.3,-117.6 35.77,-119.4 37.2,-117.6</polygon>
      </contour>
      <contour>
        <MMI units="">6</MMI>
        <PGA units="cm/s/s">118.0</PGA>
        <PGV units="cm/s">11.5</PGV>
        <polygon number="5">36.5,-117.6 35.77,-116.7 35.0,-117.6 35.77,-118.5 36.5,-117.6</polygon>
      </contour>
      <contour>
        <MMI units="">8</MMI>
        <PGA units="cm/s/s">412.0</PGA>
        <PGV units="cm/s">48.0</PGV>
        <polygon number="5">35.95,-117.6 35.77,-117.38 35.59,-117.6 35.77,-117.82 35.95,-117.6</polygon>
      </contour>
    </gmcontour_pred>
  </gm_info>
</event_message>
