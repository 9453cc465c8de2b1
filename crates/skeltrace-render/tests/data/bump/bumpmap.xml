<!-- A bump-mapped diffuse sphere (height.png of the BSDF tests, tiled 4 × 2) lit by one
     tilted area light from the upper left, in the plugin scenes' room. -->
<scene version="3.0.0">
	<default name="scale" value="1"/>
	<include filename="../plugins/room.xml"/>
	<shape type="sphere">
		<point name="center" x="0" y="0.9" z="0"/>
		<float name="radius" value="0.9"/>
		<bsdf type="bumpmap">
			<texture type="bitmap">
				<string name="filename" value="../../../src/bsdfs/testdata/height.png"/>
				<boolean name="raw" value="true"/>
				<transform name="to_uv"><scale x="4" y="2"/></transform>
			</texture>
			<float name="scale" value="$scale"/>
			<bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.7, 0.6"/></bsdf>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.6" y="0.6"/>
			<lookat origin="-2.5, 3, 2" target="0, 0.9, 0" up="0, 1, 0"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter>
	</shape>
</scene>
