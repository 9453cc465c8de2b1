<!-- Materials on spheres: a smooth gold conductor, rough copper (GGX), silver (Beckmann) and
     chromium; water (int_ior "water", ext_ior "air") and BK7 glass; a plastic with a bitmap
     diffuse_reflectance. On the floor, an anisotropic aluminium plate; on the right, two
     panels sharing one twosided BSDF (a red diffuse front, a rough gold back), one showing
     each face. Lit by an area light above and a sky. -->
<scene version="3.0.0">
	<default name="gold" value="Au"/>
	<include filename="room.xml"/>
	<emitter type="constant"><rgb name="radiance" value="0.3, 0.32, 0.36"/></emitter>
	<shape type="rectangle">
		<boolean name="flip_normals" value="true"/>
		<transform name="to_world">
			<scale x="1.2" y="0.6"/>
			<rotate x="1" angle="-90"/>
			<translate y="3.6" z="0.8"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="7, 7, 6.5"/></emitter>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.8" y="1.6" z="-1"/>
		<float name="radius" value="0.42"/>
		<bsdf type="conductor"><string name="material" value="$gold"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-0.7" y="1.6" z="-1"/>
		<float name="radius" value="0.42"/>
		<bsdf type="roughconductor">
			<string name="material" value="Cu"/>
			<string name="distribution" value="ggx"/>
			<float name="alpha" value="0.2"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.4" y="1.6" z="-1"/>
		<float name="radius" value="0.42"/>
		<bsdf type="roughconductor">
			<string name="material" value="Ag"/>
			<float name="alpha" value="0.08"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="1.5" y="1.6" z="-1"/>
		<float name="radius" value="0.42"/>
		<bsdf type="roughconductor">
			<string name="material" value="Cr"/>
			<string name="distribution" value="ggx"/>
			<float name="alpha" value="0.35"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-1.6" y="0.45" z="0.3"/>
		<float name="radius" value="0.45"/>
		<bsdf type="dielectric">
			<string name="int_ior" value="water"/>
			<string name="ext_ior" value="air"/>
		</bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="-0.5" y="0.45" z="0.3"/>
		<float name="radius" value="0.45"/>
		<bsdf type="dielectric"><string name="int_ior" value="bk7"/></bsdf>
	</shape>
	<shape type="sphere">
		<point name="center" x="0.6" y="0.45" z="0.3"/>
		<float name="radius" value="0.45"/>
		<bsdf type="plastic">
			<string name="int_ior" value="polypropylene"/>
			<texture type="bitmap" name="diffuse_reflectance">
				<string name="filename" value="tiles.png"/>
			</texture>
		</bsdf>
	</shape>
	<bsdf type="twosided" id="two_faces">
		<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.15, 0.1"/></bsdf>
		<bsdf type="roughconductor">
			<string name="material" value="$gold"/>
			<float name="alpha" value="0.15"/>
		</bsdf>
	</bsdf>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.3" y="0.4"/>
			<rotate y="1" angle="-20"/>
			<translate x="1.45" y="0.45" z="0.5"/>
		</transform>
		<ref id="two_faces"/>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.3" y="0.4"/>
			<rotate y="1" angle="160"/>
			<translate x="2.1" y="0.45" z="0.3"/>
		</transform>
		<ref id="two_faces"/>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="2.4" y="0.5"/>
			<rotate x="1" angle="-90"/>
			<translate y="0.01" z="1.4"/>
		</transform>
		<bsdf type="roughconductor">
			<string name="material" value="Al"/>
			<string name="distribution" value="ggx"/>
			<float name="alpha_u" value="0.05"/>
			<float name="alpha_v" value="0.3"/>
		</bsdf>
	</shape>
</scene>
