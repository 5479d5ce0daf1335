<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE params SYSTEM "params.dtd">
<!-- TORCS 1.3.7 + scr_server race file: run it with   torcs -r /ABSOLUTE/PATH/TO/race-ruudskogen.xml
     (console mode, no window; the path must be absolute and end in .xml).
     One scr_server car alone on road track ruudskogen, 2 laps. The car is scr_server robot index 0, which
     listens on UDP port 3001; robot k listens on 3001 + k: torcs_link::race_file_for_index(xml, k)
     rewrites "idx" and "focused idx" below so that job k of a run gets its own server. -->
<params name="Quick Race">
  <section name="Header">
    <attstr name="name" val="Quick Race"/>
    <attstr name="description" val="SCR probe on ruudskogen"/>
    <attnum name="priority" val="10"/>
  </section>

  <section name="Tracks">
    <attnum name="maximum number" val="1"/>
    <section name="1">
      <attstr name="name" val="ruudskogen"/>
      <attstr name="category" val="road"/>
    </section>
  </section>

  <section name="Races">
    <section name="1">
      <attstr name="name" val="Quick Race"/>
    </section>
  </section>

  <section name="Quick Race">
    <attnum name="distance" unit="km" val="0"/>
    <attstr name="type" val="race"/>
    <attstr name="starting order" val="drivers list"/>
    <attstr name="restart" val="yes"/>
    <attnum name="laps" val="2"/>
    <attstr name="display mode" val="results only"/>
    <section name="Starting Grid">
      <attnum name="rows" val="2"/>
      <attnum name="distance to start" val="25"/>
      <attnum name="distance between columns" val="20"/>
      <attnum name="offset within a column" val="10"/>
      <attnum name="initial speed" val="0"/>
      <attnum name="initial height" val="0.2"/>
    </section>
  </section>

  <section name="Drivers">
    <attnum name="maximum number" val="40"/>
    <attnum name="focused idx" val="0"/>
    <attstr name="focused module" val="scr_server"/>
    <section name="1">
      <attnum name="idx" val="0"/>
      <attstr name="module" val="scr_server"/>
    </section>
  </section>
</params>
