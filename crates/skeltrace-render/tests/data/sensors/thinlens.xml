<!-- A thin lens focused on the green sphere: the red sphere in front and the cube and floor
     behind are out of focus. The film samples its border. -->
<scene version="3.0.0">
	<default name="aperture_radius" value="0.6"/>
	<include filename="objects.xml"/>
	<sensor type="thinlens">
		<float name="fov" value="40"/>
		<float name="aperture_radius" value="$aperture_radius"/>
		<float name="focus_distance" value="6.5"/>
		<transform name="to_world">
			<lookat origin="0, 1.6, 6.5" target="0, 0.6, 0" up="0, 1, 0"/>
		</transform>
		<film type="hdrfilm">
			<integer name="width" value="64"/>
			<integer name="height" value="64"/>
			<boolean name="sample_border" value="true"/>
			<rfilter type="tent"/>
		</film>
	</sensor>
</scene>
