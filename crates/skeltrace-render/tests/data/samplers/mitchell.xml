<!-- A 48 × 48 view of the sensor agreement objects through a mitchell filter, with the
     stratified sampler (tests/samplers_mitsuba.rs). -->
<scene version="3.0.0">
	<default name="filter" value="mitchell"/>
	<include filename="../sensors/objects.xml"/>
	<sensor type="perspective">
		<float name="fov" value="40"/>
		<transform name="to_world">
			<lookat origin="0, 1.6, 6.5" target="0, 0.6, 0" up="0, 1, 0"/>
		</transform>
		<film type="hdrfilm">
			<integer name="width" value="48"/>
			<integer name="height" value="48"/>
			<rfilter type="$filter"/>
		</film>
		<sampler type="stratified">
			<integer name="sample_count" value="64"/>
		</sampler>
	</sensor>
</scene>
